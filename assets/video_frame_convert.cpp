#include "assets/video_frame_convert.h"

extern "C" {
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <cmath>
#include <new>
#include <string>

namespace twinlabel::internal {

FramePtr MakeFrameRef(const AVFrame* source) {
  AVFrame* copy = av_frame_clone(source);
  if (copy == nullptr) throw std::bad_alloc();
  return FramePtr(copy, [](AVFrame* f) { av_frame_free(&f); });
}

size_t FrameBytes(const AVFrame* frame) {
  size_t bytes = sizeof(AVFrame);
  for (const AVBufferRef* buffer : frame->buf)
    if (buffer != nullptr) bytes += buffer->size;
  return bytes;
}

bool IsFullRangeFormat(int format) {
  return format == AV_PIX_FMT_YUVJ420P || format == AV_PIX_FMT_YUVJ422P || format == AV_PIX_FMT_YUVJ444P ||
         format == AV_PIX_FMT_YUVJ440P || format == AV_PIX_FMT_YUVJ411P;
}

bool LumaPlaneIsGrey(int format) {
  switch (format) {
    case AV_PIX_FMT_YUV420P: case AV_PIX_FMT_YUV422P: case AV_PIX_FMT_YUV444P: case AV_PIX_FMT_YUV440P:
    case AV_PIX_FMT_YUV411P: case AV_PIX_FMT_YUV410P: case AV_PIX_FMT_YUVJ420P: case AV_PIX_FMT_YUVJ422P:
    case AV_PIX_FMT_YUVJ444P: case AV_PIX_FMT_YUVJ440P: case AV_PIX_FMT_YUVJ411P: case AV_PIX_FMT_NV12:
    case AV_PIX_FMT_NV21:
      return true;
    default:
      return false;
  }
}

const cv::Mat& LimitedToFullRange() {
  static const cv::Mat table = [] {
    cv::Mat t(1, 256, CV_8UC1);
    for (int y = 0; y < 256; ++y) {
      const long full = std::lround((y - 16) * 255.0 / 219.0);
      t.at<uint8_t>(0, y) = static_cast<uint8_t>(std::clamp(full, 0L, 255L));
    }
    return t;
  }();
  return table;
}

Status BgrConverter::Convert(const AVFrame* frame, cv::Mat* bgr) {
  const int colorspace = frame->colorspace;
  const bool full_range = frame->color_range == AVCOL_RANGE_JPEG || IsFullRangeFormat(frame->format);
  if (grey_ && LumaPlaneIsGrey(frame->format)) {
    // The Y plane is the grey image: copied, or stretched from limited range (16-235) by a table. swscale's
    // GRAY8 path took about 2 ms per 1280x1024 frame here, the table about a tenth of that.
    const cv::Mat luma(frame->height, frame->width, CV_8UC1, frame->data[0], static_cast<size_t>(frame->linesize[0]));
    if (full_range) {
      luma.copyTo(*bgr);
    } else {
      cv::LUT(luma, LimitedToFullRange(), *bgr);
    }
    return Status::Ok();
  }
  if (context_ == nullptr || frame->width != width_ || frame->height != height_ || frame->format != format_ ||
      colorspace != colorspace_ || full_range != full_range_) {
    sws_freeContext(context_);
    context_ = sws_getContext(frame->width, frame->height, static_cast<AVPixelFormat>(frame->format),
                              frame->width, frame->height, grey_ ? AV_PIX_FMT_GRAY8 : AV_PIX_FMT_BGR24, kFlags,
                              nullptr, nullptr, nullptr);
    if (context_ == nullptr) {
      return Status::Error(std::string("cannot convert pixel format ") +
                           av_get_pix_fmt_name(static_cast<AVPixelFormat>(frame->format)) +
                           (grey_ ? " to grey" : " to BGR"));
    }
    int sws_space = SWS_CS_DEFAULT;
    switch (colorspace) {
      case AVCOL_SPC_BT709: sws_space = SWS_CS_ITU709; break;
      case AVCOL_SPC_FCC: sws_space = SWS_CS_FCC; break;
      case AVCOL_SPC_SMPTE240M: sws_space = SWS_CS_SMPTE240M; break;
      case AVCOL_SPC_BT2020_NCL:
      case AVCOL_SPC_BT2020_CL: sws_space = SWS_CS_BT2020; break;
      default: break;
    }
    const int* src_table = sws_getCoefficients(sws_space);
    const int* dst_table = sws_getCoefficients(SWS_CS_DEFAULT);
    sws_setColorspaceDetails(context_, src_table, full_range ? 1 : 0, dst_table, 1, 0, 1 << 16, 1 << 16);
    width_ = frame->width;
    height_ = frame->height;
    format_ = frame->format;
    colorspace_ = colorspace;
    full_range_ = full_range;
  }
  bgr->create(frame->height, frame->width, grey_ ? CV_8UC1 : CV_8UC3);
  uint8_t* dst[1] = {bgr->data};
  const int dst_stride[1] = {static_cast<int>(bgr->step[0])};
  sws_scale(context_, frame->data, frame->linesize, 0, frame->height, dst, dst_stride);
  return Status::Ok();
}

}  // namespace twinlabel::internal
