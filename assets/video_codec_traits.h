#pragma once
// What the FFmpeg-backed VideoSource may assume of a codec's decoder (internal to the FFmpeg-based video files of
// assets/): whether frame threading and skipping non-reference pictures keep every decoded frame exact.
extern "C" {
#include <libavcodec/avcodec.h>
}

namespace twinlabel::internal {

// Codecs whose frame-threaded decoder gives bit-identical frames after a flush and seek (checked by the tests).
// Theora/VP3 does not: after seeking back, a frame-threaded decode differs from the sequential one.
inline bool FrameThreadingIsExact(AVCodecID codec) {
  switch (codec) {
    case AV_CODEC_ID_H264:
    case AV_CODEC_ID_HEVC:
    case AV_CODEC_ID_VP8:
    case AV_CODEC_ID_VP9:
    case AV_CODEC_ID_AV1:
    case AV_CODEC_ID_MPEG4:
    case AV_CODEC_ID_MJPEG:
      return true;
    default:
      return false;
  }
}

// Codecs whose decoder skips non-reference pictures on AVDISCARD_NONREF without touching any other picture (no
// later frame predicts from them), so a seek may drop those shown before its target (mpv's hr-seek framedrop).
inline bool CanSkipNonReference(AVCodecID codec) {
  return codec == AV_CODEC_ID_H264 || codec == AV_CODEC_ID_HEVC;
}

}  // namespace twinlabel::internal
