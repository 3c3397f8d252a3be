#pragma once
// Decoded FFmpeg frames to the images VideoSource hands out (internal to the FFmpeg-based video files of assets/).
// BgrConverter turns a decoder frame in whatever pixel format it came out (YUV, NV12, ...) into BGR24 or GRAY8 with
// libswscale, honouring the frame's colour matrix and range like FFmpeg's scale filter; grey output from 8-bit YUV
// is taken straight from the luma plane (stretched by a table when limited range), about ten times faster than
// swscale's GRAY8 path.
// The frame helpers keep a decoded frame alive by reference, without copying pixels, so the frame cache can hold it
// and convert it only when asked for, and size it for the cache's byte budget.
extern "C" {
#include <libavutil/frame.h>
#include <libswscale/swscale.h>
}

#include <cstddef>
#include <memory>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace twinlabel::internal {

using FramePtr = std::shared_ptr<AVFrame>;

// A new reference to `source`'s buffers (no pixel copy), freed with its last owner. Throws std::bad_alloc.
FramePtr MakeFrameRef(const AVFrame* source);
// Bytes a frame holds in memory (its buffers and the AVFrame itself), for the frame cache's budget.
size_t FrameBytes(const AVFrame* frame);
// The deprecated YUVJ formats, which are full range (0-255) whatever the frame's color_range says.
bool IsFullRangeFormat(int format);
// 8-bit YUV layouts whose first plane is the full-resolution luma.
bool LumaPlaneIsGrey(int format);
// Limited-range luma (16 black, 235 white) to full range, rounded and clamped.
const cv::Mat& LimitedToFullRange();

// YUV (or any decoder format) to BGR24 or GRAY8, honouring the frame's colour matrix and range like FFmpeg's scale
// filter.
class BgrConverter {
 public:
  explicit BgrConverter(bool grey) : grey_(grey) {}
  ~BgrConverter() { sws_freeContext(context_); }

  Status Convert(const AVFrame* frame, cv::Mat* bgr);

 private:
  // Plain bicubic takes swscale's SIMD unscaled path (about 7 ms for 1280x1024 against 160 ms with
  // accurate_rnd+full_chroma_int) and equals what the ffmpeg CLI does by default.
  static constexpr int kFlags = SWS_BICUBIC;
  const bool grey_;
  SwsContext* context_ = nullptr;
  int width_ = 0, height_ = 0, format_ = -1, colorspace_ = -1;
  bool full_range_ = false;
};

}  // namespace twinlabel::internal
