#pragma once
// Small helpers shared by the FFmpeg-based video files of assets/ (internal; not for other layers).
extern "C" {
#include <libavutil/error.h>
#include <libavutil/log.h>
}
#include <mutex>
#include <string>

namespace twinlabel::internal {

// FFmpeg error code as text, e.g. "Invalid data found when processing input".
inline std::string AvErrorText(int code) {
  char buffer[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buffer, sizeof(buffer));
  return buffer;
}

// FFmpeg logs fatal errors only: x264 statistics, demuxer chatter and the decoder's complaints while probing open
// GOPs would flood stderr, and every failure that matters reaches the caller as a Status.
inline void QuietFfmpegLogs() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (av_log_get_level() > AV_LOG_FATAL) av_log_set_level(AV_LOG_FATAL);
  });
}

}  // namespace twinlabel::internal
