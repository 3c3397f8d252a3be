#include "labelling/project_setup.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "assets/calibration_io.h"
#include "assets/calibration_size.h"
#include "assets/twin_guess.h"
#include "assets/twin_io.h"
#include "assets/video_source.h"

namespace twinlabel {
namespace {

// 70 -> "70", 72.5 -> "72.5".
std::string FormatNumber(double v) {
  if (std::abs(v - std::round(v)) < 1e-9 && std::abs(v) < 1e9) return std::to_string(static_cast<long long>(std::round(v)));
  return nlohmann::json(v).dump();
}

}  // namespace

StatusOr<AddSequenceResult> AddSequenceFromFiles(ProjectStore& store, const AddSequenceOptions& options) {
  if (!options.Check())
    return Status::Error("a sequence needs a video, a twin and either a calibration or a field of view (not both)");
  if (options.side != "" && options.side != "left" && options.side != "right")
    return Status::Error("--side must be 'left' or 'right', not '" + options.side + "'");
  if (store.read_only())
    return Status::Error("cannot add a sequence: project " + store.path() + " is read-only (" +
                         store.read_only_reason() + ")");
  StatusOr<std::vector<SequenceRecord>> existing = store.ListSequences();
  if (!existing.ok()) return existing.status();
  const std::string video_rel = store.RelativePath(options.video_path);
  for (const SequenceRecord& s : *existing)
    if (s.video_path == video_rel)
      return Status::Error("the project already has sequence '" + s.name + "' for " + options.video_path);

  VideoOpenOptions video_options;
  StatusOr<std::unique_ptr<VideoSource>> video = VideoSource::Open(options.video_path, video_options);
  if (!video.ok()) return video.status().WithContext(options.video_path);
  const VideoInfo info = (*video)->info();
  video->reset();
  AddSequenceResult result;
  CameraModel cam;
  if (options.fov_deg > 0.0) {
    StatusOr<CameraModel> guessed = EstimatedCamera(info.width, info.height, options.fov_deg);
    if (!guessed.ok()) return guessed.status();
    cam = *guessed;
    result.calibration_mark = "estimated:fov=" + FormatNumber(options.fov_deg);
    result.warnings.push_back("no calibration: the intrinsics are estimated from a " + FormatNumber(options.fov_deg) +
                              " degree horizontal field of view (fx = fy = " + std::to_string(cam.fx) +
                              " px, no distortion); replace them with `twinlabel calib set` when you have one");
  } else {
    StatusOr<VideoCamera> loaded = LoadCameraForVideo(options.calibration_path, info.width, info.height);
    if (!loaded.ok())
      return loaded.status().WithContext("cannot use calibration " + options.calibration_path + " for video " +
                                         options.video_path);
    cam = loaded->camera;
    result.warnings = loaded->warnings;
  }
  TwinLoadOptions twin_options;
  twin_options.allow_outside_paths = options.allow_outside_paths;
  TwinLoadReport twin_report;
  StatusOr<PatientTwin> twin = LoadTwin(options.twin_path, twin_options, &twin_report);
  if (!twin.ok()) return twin.status().WithContext(options.twin_path);
  for (const std::string& w : twin_report.warnings) result.warnings.push_back("twin: " + w);
  if (twin_report.source_kind == "folder") {
    // Names, roles and colours were guessed from file names: say which guesses are doubtful.
    std::string units;
    for (const std::string& w : ReviewTwinGuesses(&*twin, /*fix=*/false, &units))
      result.warnings.push_back("twin: " + w);
  }

  Status written = store.RunInTransaction([&]() -> Status {
    const std::string twin_rel = store.RelativePath(options.twin_path);
    StatusOr<std::vector<TwinRecord>> twins = store.ListTwins();
    if (!twins.ok()) return twins.status();
    for (const TwinRecord& t : *twins)
      if (t.description_path == twin_rel) {
        result.twin = t;
        result.twin_reused = true;
      }
    if (!result.twin_reused) {
      TwinRecord record;
      record.name = twin->name;
      record.description_path = options.twin_path;
      record.prototype_from_twin = twin->prototype_from_twin;
      for (const TwinStructure& s : twin->structures) {
        TwinStructureRecord r;
        r.name = s.name;
        r.role = s.role;
        r.file = s.file;
        r.color = s.color;
        r.opacity = s.opacity;
        r.visible = s.visible;
        record.structures.push_back(r);
      }
      StatusOr<int64_t> id = store.AddTwin(record);
      if (!id.ok()) return id.status();
      StatusOr<TwinRecord> stored = store.GetTwin(*id);
      if (!stored.ok()) return stored.status();
      result.twin = *stored;
    }
    SequenceRecord seq;
    seq.name = options.name;
    seq.video_path = options.video_path;
    seq.calibration_path = options.fov_deg > 0.0 ? std::string() : options.calibration_path;
    seq.twin_id = result.twin.id;
    seq.patient_id = options.patient_id;
    seq.side = options.side;
    seq.fps = std::isfinite(info.fps) ? info.fps : 0.0;
    seq.frame_count = info.frame_count;
    seq.width = info.width;
    seq.height = info.height;
    seq.fx = cam.fx;
    seq.fy = cam.fy;
    seq.cx = cam.cx;
    seq.cy = cam.cy;
    seq.dist = cam.Distortion();
    StatusOr<int64_t> id = store.AddSequence(seq);
    if (!id.ok()) return id.status();
    StatusOr<SequenceRecord> stored = store.GetSequence(*id);
    if (!stored.ok()) return stored.status();
    result.sequence = *stored;
    if (!result.calibration_mark.empty())
      if (Status s = store.SetSetting(CalibrationSettingKey(*id), result.calibration_mark); !s.ok()) return s;
    if (options.allow_outside_paths && !result.twin_reused)
      if (Status s = store.SetSetting("twin." + std::to_string(result.twin.id) + ".allow_outside_paths", "true");
          !s.ok())
        return s;
    return Status::Ok();
  });
  if (!written.ok()) return written;
  return result;
}

StatusOr<CameraModel> EstimatedCamera(int width, int height, double horizontal_fov_deg) {
  if (!(horizontal_fov_deg > 0.0 && horizontal_fov_deg < 180.0))
    return Status::Error("the field of view must be between 0 and 180 degrees, not " +
                         nlohmann::json(horizontal_fov_deg).dump());
  if (width <= 0 || height <= 0) return Status::Error("the video has no image size");
  const double f = 0.5 * width / std::tan(0.5 * horizontal_fov_deg * M_PI / 180.0);
  const Eigen::Matrix3d K =
      (Eigen::Matrix3d() << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1).finished();
  return CameraModel::FromK(K, width, height, {});
}

std::string CalibrationSettingKey(int64_t sequence_id) {
  return "sequence." + std::to_string(sequence_id) + ".calibration";
}

StatusOr<std::string> SequenceCalibrationMark(const ProjectStore& store, int64_t sequence_id) {
  StatusOr<std::optional<std::string>> value = store.GetSetting(CalibrationSettingKey(sequence_id));
  if (!value.ok()) return value.status();
  return value->value_or("");
}

nlohmann::json IntrinsicsSources(const ProjectStore& store, const std::vector<SequenceRecord>& sequences) {
  nlohmann::json out = nlohmann::json::object();
  for (const SequenceRecord& s : sequences) {
    StatusOr<std::string> mark = SequenceCalibrationMark(store, s.id);
    out[s.name] = !mark.ok() ? "unknown" : mark->empty() ? "calibration" : *mark;
  }
  return out;
}

bool TwinAllowsOutsidePaths(const ProjectStore& store, int64_t twin_id) {
  StatusOr<std::optional<std::string>> value =
      store.GetSetting("twin." + std::to_string(twin_id) + ".allow_outside_paths");
  return value.ok() && value->has_value() && **value == "true";
}

StatusOr<VideoCamera> LoadCameraForVideo(const std::string& calibration_path, int width, int height) {
  StatusOr<Calibration> calibration = LoadCalibration(calibration_path, width, height);
  if (!calibration.ok()) return calibration.status().WithContext(calibration_path);
  // A calibration for another resolution would give every pose of the sequence the wrong camera: a pure resize
  // is scaled (and said so), anything else is refused.
  const CalibrationSizeCheck size_check = CompareCalibrationSize(calibration->left, width, height);
  StatusOr<CameraModel> scaled = CameraForVideo(calibration->left, width, height);
  if (!scaled.ok()) return scaled.status();
  VideoCamera out;
  out.camera = *scaled;
  if (!size_check.same_size) out.warnings.push_back(size_check.message + "; the sequence uses the scaled camera");
  return out;
}

}  // namespace twinlabel
