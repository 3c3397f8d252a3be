#include "assets/video_source.h"

#include <filesystem>

#include "assets/image_sequence.h"
#include "assets/video_ffmpeg_source.h"

namespace twinlabel {

bool VideoOpenOptions::Check() const {
  return decode_threads >= 0 && prefetch_ahead >= 0 && image_sequence_fps > 0.0;
}

StatusOr<std::unique_ptr<VideoSource>> VideoSource::Open(const std::string& path, const VideoOpenOptions& options) {
  if (!options.Check()) return Status::Error("invalid video open options (threads >= 0, fps > 0)");
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return OpenImageSequence(path, options);
  if (!std::filesystem::exists(path, error)) return Status::Error("no such video file: " + path);
  return internal::OpenFfmpegVideoSource(path, options);
}

}  // namespace twinlabel
