#include "labelling/sequence_context.h"

#include <filesystem>

#include "assets/twin_io.h"
#include "labelling/project_setup.h"

namespace twinlabel {

CameraModel SequenceCamera(const SequenceRecord& sequence) {
  CameraModel cam;
  cam.width = sequence.width;
  cam.height = sequence.height;
  cam.fx = sequence.fx;
  cam.fy = sequence.fy;
  cam.cx = sequence.cx;
  cam.cy = sequence.cy;
  cam.num_dist = static_cast<int>(std::min<size_t>(sequence.dist.size(), 8));
  for (int i = 0; i < cam.num_dist; ++i) cam.dist[i] = sequence.dist[i];
  return cam;
}

StatusOr<SequenceContext> LoadSequenceContext(const ProjectStore& store, const SequenceRecord& sequence,
                                              bool open_video) {
  SequenceContext ctx;
  ctx.sequence = sequence;
  ctx.camera = SequenceCamera(sequence);
  if (Status s = ctx.camera.Validate(); !s.ok())
    return s.WithContext("sequence '" + sequence.name + "' has no usable camera");
  if (sequence.twin_id == 0) return Status::Error("sequence '" + sequence.name + "' has no twin");
  auto twin_record = store.GetTwin(sequence.twin_id);
  if (!twin_record.ok()) return twin_record.status();
  ctx.twin_record = *twin_record;
  const std::string twin_path = store.ResolvePath(twin_record->description_path);
  if (!std::filesystem::exists(twin_path))
    return Status::Error("twin '" + twin_record->description_path + "' not found (looked for " + twin_path +
                         "); relink it");
  TwinLoadOptions twin_options;
  twin_options.allow_outside_paths = TwinAllowsOutsidePaths(store, twin_record->id);
  auto twin = LoadTwin(twin_path, twin_options);
  if (!twin.ok()) return twin.status().WithContext(twin_path);
  ctx.twin = std::move(*twin);
  // The store's display state wins over the description's, matched by structure name.
  for (TwinStructure& s : ctx.twin.structures) {
    for (const TwinStructureRecord& r : twin_record->structures) {
      if (r.name != s.name) continue;
      s.color = r.color;
      s.opacity = r.opacity;
      s.visible = r.visible;
    }
  }
  if (twin_record->prototype_from_twin) ctx.twin.prototype_from_twin = twin_record->prototype_from_twin;
  if (open_video) {
    const std::string video_path = store.ResolvePath(sequence.video_path);
    if (!std::filesystem::exists(video_path))
      return Status::Error("video '" + sequence.video_path + "' not found (looked for " + video_path + "); relink it");
    // A project file names its own paths: a device or a FIFO there would hang or flood the decoder.
    std::error_code ec;
    if (!std::filesystem::is_regular_file(video_path, ec) && !std::filesystem::is_directory(video_path, ec))
      return Status::Error("video '" + sequence.video_path + "' (" + video_path +
                           ") is neither a file nor an image folder; relink it");
    auto video = VideoSource::Open(video_path);
    if (!video.ok()) return video.status().WithContext(video_path);
    // A relinked or replaced video of another size would be drawn with the wrong camera.
    const VideoInfo& info = (*video)->info();
    if (info.width != ctx.camera.width || info.height != ctx.camera.height)
      return Status::Error("video '" + sequence.video_path + "' is " + std::to_string(info.width) + "x" +
                           std::to_string(info.height) + " but sequence '" + sequence.name + "' was calibrated for " +
                           std::to_string(ctx.camera.width) + "x" + std::to_string(ctx.camera.height) +
                           " images; relink the original video or add the sequence again with its calibration");
    ctx.video = std::move(*video);
  }
  return ctx;
}

Status RequirePrototypeRegistration(const ProjectStore& store, const SequenceContext& ctx,
                                    const std::string& project_path, const std::string& why) {
  if (ctx.twin.prototype_from_twin) return Status::Ok();
  const std::string twin =
      ctx.twin_record.description_path.empty() ? "TWIN" : store.ResolvePath(ctx.twin_record.description_path);
  return Status::Error(why + ", but the twin of sequence " + ctx.sequence.name +
                       " has no prototype_from_twin. Register the twin first: `twinlabel register canonical '" + twin +
                       "' --project " + project_path + "`");
}

}  // namespace twinlabel
