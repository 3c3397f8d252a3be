#include "labelling/sequence_load.h"

#include <cmath>
#include <filesystem>

#include "assets/calibration_io.h"
#include "assets/twin_io.h"
#include "labelling/project_setup.h"

namespace twinlabel {
namespace {

// The sequence's twin with the store's display state and prototype_from_twin; the error names the stored path.
Status LoadSequenceTwin(const ProjectStore& store, SequenceLoad* load, std::string* path) {
  const SequenceRecord& sequence = load->context.sequence;
  if (sequence.twin_id == 0) return Status::Error("sequence '" + sequence.name + "' has no twin");
  auto twin_record = store.GetTwin(sequence.twin_id);
  if (!twin_record.ok()) return twin_record.status();
  load->context.twin_record = *twin_record;
  const std::string twin_path = store.ResolvePath(twin_record->description_path);
  *path = twin_path;
  if (!std::filesystem::exists(twin_path))
    return Status::Error("twin '" + twin_record->description_path + "' not found (looked for " + twin_path +
                         "); relink it");
  TwinLoadOptions twin_options;
  twin_options.allow_outside_paths = TwinAllowsOutsidePaths(store, twin_record->id);
  auto twin = LoadTwin(twin_path, twin_options);
  if (!twin.ok()) return twin.status().WithContext(twin_path);
  load->context.twin = std::move(*twin);
  // The store's display state wins over the description's, matched by structure name.
  for (TwinStructure& s : load->context.twin.structures) {
    for (const TwinStructureRecord& r : twin_record->structures) {
      if (r.name != s.name) continue;
      s.color = r.color;
      s.opacity = r.opacity;
      s.visible = r.visible;
    }
  }
  if (twin_record->prototype_from_twin) load->context.twin.prototype_from_twin = twin_record->prototype_from_twin;
  load->twin_loaded = true;
  return Status::Ok();
}

// The sequence's video, refused when it is not a file or image folder or not of the camera's size (camera width
// 0: any size).
Status OpenSequenceVideo(const ProjectStore& store, const VideoOpenOptions& options, SequenceLoad* load,
                         std::string* path) {
  const SequenceRecord& sequence = load->context.sequence;
  const std::string video_path = store.ResolvePath(sequence.video_path);
  *path = video_path;
  if (!std::filesystem::exists(video_path))
    return Status::Error("video '" + sequence.video_path + "' not found (looked for " + video_path + "); relink it");
  // A project file names its own paths: a device or a FIFO there would hang or flood the decoder.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(video_path, ec) && !std::filesystem::is_directory(video_path, ec))
    return Status::Error("video '" + sequence.video_path + "' (" + video_path +
                         ") is neither a file nor an image folder; relink it");
  auto video = VideoSource::Open(video_path, options);
  if (!video.ok()) return video.status().WithContext(video_path);
  // A relinked or replaced video of another size would be drawn with the wrong camera.
  const VideoInfo& info = (*video)->info();
  if (load->context.camera.width > 0 && (info.width != load->context.camera.width || info.height != load->context.camera.height))
    return Status::Error("video '" + sequence.video_path + "' is " + std::to_string(info.width) + "x" +
                         std::to_string(info.height) + " but sequence '" + sequence.name + "' was calibrated for " +
                         std::to_string(load->context.camera.width) + "x" + std::to_string(load->context.camera.height) +
                         " images; relink the original video or add the sequence again with its calibration");
  load->context.video = std::move(*video);
  load->video_path = video_path;
  return Status::Ok();
}

// Tolerant mode without usable intrinsics: the sequence's calibration file, else nothing (width 0).
void FallBackToCalibrationFile(const ProjectStore& store, const Status& why, SequenceLoad* load) {
  const SequenceRecord& sequence = load->context.sequence;
  load->context.camera = CameraModel();
  load->context.camera.width = 0;
  if (sequence.calibration_path.empty()) {
    load->problems.push_back({LoadProblem::Kind::kCalibration, "", why.message()});
    return;
  }
  const std::string path = store.ResolvePath(sequence.calibration_path);
  auto calib = LoadCalibration(path, sequence.width, sequence.height);
  if (calib.ok()) load->context.camera = calib->left;
  else load->problems.push_back({LoadProblem::Kind::kCalibration, path, calib.status().message()});
}

// Tolerant mode without any camera but with a video: a 60 degree horizontal field of view, so that the twin can
// still be shown.
void GuessCamera(SequenceLoad* load) {
  const VideoInfo& info = load->context.video->info();
  const double f = 0.5 * info.width / std::tan(30.0 * M_PI / 180.0);
  load->context.camera = *CameraModel::FromK((Eigen::Matrix3d() << f, 0, (info.width - 1) * 0.5, 0, f,
                                     (info.height - 1) * 0.5, 0, 0, 1).finished(),
                                    info.width, info.height);
  load->problems.push_back({LoadProblem::Kind::kCalibration, "", "no intrinsics: using a 60 degree guess"});
}

}  // namespace

StatusOr<SequenceLoad> LoadSequence(const ProjectStore& store, const SequenceRecord& sequence,
                                    const SequenceLoadOptions& options) {
  SequenceLoad load;
  SequenceContext& ctx = load.context;
  ctx.sequence = sequence;
  ctx.camera = SequenceCamera(sequence);
  if (Status s = ctx.camera.Validate(); !s.ok()) {
    s = s.WithContext("sequence '" + sequence.name + "' has no usable camera");
    if (!options.tolerant) return s;
    FallBackToCalibrationFile(store, s, &load);
  }
  std::string path;
  if (Status s = LoadSequenceTwin(store, &load, &path); !s.ok()) {
    if (!options.tolerant) return s;
    load.problems.push_back({LoadProblem::Kind::kTwin, path, s.message()});
  }
  if (options.open_video) {
    if (Status s = OpenSequenceVideo(store, options.video, &load, &path); !s.ok()) {
      if (!options.tolerant) return s;
      load.problems.push_back({LoadProblem::Kind::kVideo, path, s.message()});
    } else if (ctx.camera.width == 0) {
      GuessCamera(&load);
    }
  }
  return load;
}


}  // namespace twinlabel
