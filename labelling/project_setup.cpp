#include "labelling/project_setup.h"

#include <cmath>

#include "assets/calibration_io.h"
#include "assets/calibration_size.h"
#include "assets/twin_io.h"
#include "assets/video_source.h"

namespace twinlabel {

StatusOr<AddSequenceResult> AddSequenceFromFiles(ProjectStore& store, const AddSequenceOptions& options) {
  if (!options.Check()) return Status::Error("a sequence needs a video, a calibration and a twin");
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
  StatusOr<Calibration> calibration = LoadCalibration(options.calibration_path, info.width, info.height);
  if (!calibration.ok()) return calibration.status().WithContext(options.calibration_path);
  StatusOr<PatientTwin> twin = LoadTwin(options.twin_path);
  if (!twin.ok()) return twin.status().WithContext(options.twin_path);

  AddSequenceResult result;
  // A calibration for another resolution would give every pose of the sequence the wrong camera: a pure resize
  // is scaled (and said so), anything else is refused.
  const CalibrationSizeCheck size_check = CompareCalibrationSize(calibration->left, info.width, info.height);
  StatusOr<CameraModel> scaled = CameraForVideo(calibration->left, info.width, info.height);
  if (!scaled.ok())
    return scaled.status().WithContext("cannot use calibration " + options.calibration_path + " for video " +
                                       options.video_path);
  if (!size_check.same_size) result.warnings.push_back(size_check.message + "; the sequence uses the scaled camera");
  const CameraModel& cam = *scaled;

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
    seq.calibration_path = options.calibration_path;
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
    return Status::Ok();
  });
  if (!written.ok()) return written;
  return result;
}

}  // namespace twinlabel
