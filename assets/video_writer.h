#pragma once
// H.264 encoder (libavcodec, yuv420p, MP4 container) for synthetic scenes and AR review videos.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/status.h"

namespace twinlabel {

struct VideoWriterOptions {
  double fps = 30.0;
  int gop = 30;            // keyframe interval (frames)
  int max_b_frames = 0;    // 0 = no B-frames (simplest exact seeking); tests also write B-frame files
  int crf = 18;            // x264 constant rate factor (lower = better)
  std::string preset = "veryfast";
  int threads = 0;         // 0 = libavcodec's choice
  bool open_gop = false;   // x264 open GOPs (leading B-frames reference the previous GOP); for seek tests
  bool faststart = true;   // MP4: index (moov) at the front, so a truncated file keeps its earlier frames
  std::string encoder = "libx264";  // FFmpeg encoder name; falls back to any H.264 encoder when missing
  bool Check() const;
};

class VideoWriter {
 public:
  virtual ~VideoWriter() = default;
  // Width and height must be even (yuv420p).
  static StatusOr<std::unique_ptr<VideoWriter>> Open(const std::string& path, int width, int height,
                                                     const VideoWriterOptions& options = {});
  // Appends one 8-bit BGR frame of the opened size.
  virtual Status Write(const cv::Mat& bgr) = 0;
  // Flushes the encoder and writes the trailer; also called by the destructor when not called before.
  virtual Status Close() = 0;
};

}  // namespace twinlabel
