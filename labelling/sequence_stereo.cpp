#include "labelling/sequence_stereo.h"

#include "assets/video_source.h"

namespace twinlabel {
namespace {

StatusOr<Calibration> LoadStereoCalibration(const std::string& path, int width, int height) {
  StatusOr<Calibration> c = LoadCalibration(path, width, height);
  if (!c.ok()) return c.status().WithContext(path);
  if (!c->IsStereo())
    return Status::Error(path + ": a mono calibration; a stereo sequence needs right_camera_matrix, R and T "
                                "(right_from_left, mm)");
  if (c->left.width != width || c->left.height != height)
    return Status::Error(path + ": the stereo calibration is for " + std::to_string(c->left.width) + "x" +
                         std::to_string(c->left.height) + " images, the sequence's video is " +
                         std::to_string(width) + "x" + std::to_string(height));
  return c;
}

}  // namespace

StatusOr<SequenceStereoRecord> AttachStereoFromFiles(ProjectStore& store, int64_t sequence_id,
                                                     const AttachStereoOptions& options) {
  if (options.right_video_path.empty()) return Status::Error("a stereo sequence needs a right video (--right-video)");
  if (options.layout != "two-files")
    return Status::Error("stereo layout '" + options.layout +
                         "' cannot be stored in a project yet: give the right view as its own video (two-files); "
                         "packed videos can be registered with `twinlabel register stereo --layout`");
  StatusOr<SequenceRecord> seq = store.GetSequence(sequence_id);
  if (!seq.ok()) return seq.status();
  StatusOr<std::unique_ptr<VideoSource>> right = VideoSource::Open(options.right_video_path, VideoOpenOptions());
  if (!right.ok()) return right.status().WithContext(options.right_video_path);
  const VideoInfo info = (*right)->info();
  if (info.width != seq->width || info.height != seq->height)
    return Status::Error(options.right_video_path + ": the right video is " + std::to_string(info.width) + "x" +
                         std::to_string(info.height) + ", the left (sequence '" + seq->name + "') " +
                         std::to_string(seq->width) + "x" + std::to_string(seq->height));
  if (info.frame_count != seq->frame_count)
    return Status::Error(options.right_video_path + ": the right video has " + std::to_string(info.frame_count) +
                         " frames, the left (sequence '" + seq->name + "') " + std::to_string(seq->frame_count));
  const std::string calibration =
      options.calibration_path.empty() ? store.ResolvePath(seq->calibration_path) : options.calibration_path;
  StatusOr<Calibration> c = LoadStereoCalibration(calibration, seq->width, seq->height);
  if (!c.ok()) return c.status();
  SequenceStereoRecord record;
  record.sequence_id = seq->id;
  record.layout = options.layout;
  record.right_video_path = options.right_video_path;
  record.calibration_path = options.calibration_path;
  if (Status s = store.SetSequenceStereo(record); !s.ok()) return s;
  StatusOr<std::optional<SequenceStereoRecord>> stored = store.GetSequenceStereo(seq->id);
  if (!stored.ok()) return stored.status();
  return **stored;
}

StatusOr<std::optional<SequenceStereo>> LoadSequenceStereo(const ProjectStore& store, const SequenceRecord& sequence) {
  StatusOr<std::optional<SequenceStereoRecord>> record = store.GetSequenceStereo(sequence.id);
  if (!record.ok()) return record.status();
  if (!record->has_value()) return std::optional<SequenceStereo>();
  SequenceStereo out;
  out.record = **record;
  out.left_video = store.ResolvePath(sequence.video_path);
  out.right_video = store.ResolvePath(out.record.right_video_path);
  out.calibration = store.ResolvePath(out.record.calibration_path.empty() ? sequence.calibration_path
                                                                          : out.record.calibration_path);
  StatusOr<Calibration> c = LoadStereoCalibration(out.calibration, sequence.width, sequence.height);
  if (!c.ok()) return c.status();
  out.stereo = std::move(*c);
  return std::optional<SequenceStereo>(std::move(out));
}

}  // namespace twinlabel
