#pragma once
// The FFmpeg-backed VideoSource (files and streams libavformat can open). Use VideoSource::Open instead.
#include <memory>
#include <string>

#include "assets/video_source.h"

namespace twinlabel::internal {

StatusOr<std::unique_ptr<VideoSource>> OpenFfmpegVideoSource(const std::string& path,
                                                             const VideoOpenOptions& options);

}  // namespace twinlabel::internal
