#include "labelling/sequence_context.h"

#include "labelling/sequence_load.h"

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
  SequenceLoadOptions options;
  options.open_video = open_video;
  StatusOr<SequenceLoad> loaded = LoadSequence(store, sequence, options);
  if (!loaded.ok()) return loaded.status();
  return std::move(loaded->context);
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
