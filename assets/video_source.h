#pragma once
// Frame-exact video access (FFmpeg libs). Frame numbers are 0-based indices in presentation order, taken from a
// packet index built at open; they never come from time x fps.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel {

struct VideoInfo {
  int width = 0;
  int height = 0;
  double fps = 0.0;            // average frame rate (frames / duration); VFR files keep per-frame times
  int64_t frame_count = 0;     // decodable frames in presentation order
  std::string codec;           // e.g. "h264"
  std::string container;       // e.g. "mov,mp4,m4a,3gp,3g2,mj2"
  int max_gop = 0;             // longest distance between keyframes (frames)
  int num_keyframes = 0;
  bool variable_frame_rate = false;
  bool is_image_sequence = false;
  std::vector<double> frame_times_s;  // presentation time of each frame (s), frame_count entries
  std::string damage;          // empty, or why frames stop early (truncated or damaged file)
};

struct VideoOpenOptions {
  // Frame cache cap in bytes (LRU over decoded frames).
  size_t cache_bytes = size_t(1) << 30;
  // Background prefetch of frames around the last requested one.
  bool prefetch = false;
  // Where to cache the frame index (empty: DefaultVideoIndexCachePath, in the user's cache folder).
  std::string index_cache_path;
  // Read and write the index cache at all (off: always scan the packets).
  bool use_index_cache = true;
  // Decoder threads (0 = one per core). Frame threading adds latency, never changes which frame is returned.
  int decode_threads = 0;
  // Frames decoded ahead of the last request by the prefetch thread.
  int prefetch_ahead = 8;
  // Frame() returns 8-bit grey (the luma, full range, as cvtColor BGR2GRAY of the colour frame gives within a level)
  // instead of BGR: trackers need no colour, and converting straight from YUV skips a BGR image per frame.
  bool grey = false;
  // A jump that seeks (not a neighbour of the last request, not reached by decoding on) lets H.264 / HEVC skip the
  // non-reference frames shown before its target: the same picture with less decoding, but those frames are not
  // cached. Steps to a neighbour and requests reached by decoding on (playback) decode and cache every frame.
  bool skip_nonref_on_jump = true;
  // Frame rate given to image-sequence folders (they carry no timing).
  double image_sequence_fps = 25.0;
  bool Check() const;
};

// Work counters of a VideoSource, for tests and benchmarks.
struct VideoSourceStats {
  int64_t frames_decoded = 0;  // frames produced by the decoder (including those only cached)
  int64_t seeks = 0;           // demuxer seeks
  int64_t cache_hits = 0;
  int64_t cache_misses = 0;
  size_t cache_bytes = 0;
  bool index_from_cache = false;  // the frame index came from the on-disk cache
};

// A decoded video or an image-sequence folder (PNG/JPG in natural sort order). Thread-safe: Frame() may be called
// from several threads (calls are serialised internally).
class VideoSource {
 public:
  virtual ~VideoSource() = default;
  static StatusOr<std::unique_ptr<VideoSource>> Open(const std::string& path, const VideoOpenOptions& options = {});
  virtual const VideoInfo& info() const = 0;
  // Exactly decoded frame `index` as 8-bit BGR (CV_8UC3). Out-of-range or damaged frames give an error.
  virtual StatusOr<cv::Mat> Frame(int64_t index) = 0;
  virtual VideoSourceStats stats() const { return {}; }
};

}  // namespace twinlabel
