#pragma once
// Scrub proxy: a small all-intra H.264 copy of a video (frame i of the proxy is frame i of the source), so a
// timeline can be dragged with one cheap decode per frame. Built as a background job with progress and cancel.
#include <atomic>
#include <cstdint>
#include <string>

#include "core/job.h"
#include "core/status.h"

namespace twinlabel {

struct ScrubProxyOptions {
  // Longest side of the proxy in pixels (the aspect ratio is kept, sizes rounded to even).
  int max_side = 480;
  // x264 quality of the proxy (higher = smaller file).
  int crf = 28;
  // Set by the caller to stop early; the partial proxy is deleted.
  std::atomic<bool>* cancel = nullptr;
  // Written by the builder: fraction done in [0, 1].
  std::atomic<double>* progress = nullptr;
  // A job to report progress to and to take a cancel from (as cancel and progress above, for job runners).
  Job* job = nullptr;
  bool Check() const { return max_side >= 16 && crf >= 0 && crf <= 51; }
};

struct ScrubProxyResult {
  int64_t frames_written = 0;
  int width = 0;
  int height = 0;
  bool cancelled = false;
  double seconds = 0.0;
};

// Decodes `video_path` sequentially and writes the proxy to `proxy_path` (MP4, GOP 1, no B-frames).
StatusOr<ScrubProxyResult> BuildScrubProxy(const std::string& video_path, const std::string& proxy_path,
                                           const ScrubProxyOptions& options = {});

// Default proxy location for a video: in the user's cache folder (assets/user_cache.h), scrub-proxy/.
std::string ScrubProxyPath(const std::string& video_path);
// Whether a proxy file exists and was written after the video last changed (the caller still checks that its
// frame count matches the video's).
bool ScrubProxyIsCurrent(const std::string& video_path, const std::string& proxy_path);

}  // namespace twinlabel
