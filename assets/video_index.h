#pragma once
// The frame index of one video stream, built from demuxed packets without decoding: presentation order comes from
// sorting packet timestamps, so frame numbers never depend on time x fps. Cached on disk beside the video.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

struct AVFormatContext;

namespace twinlabel {

// One demuxed video packet (decode order). Timestamps in the stream time base; pts is filled from dts when the
// container gives none and the codec does not reorder.
struct VideoPacketEntry {
  int64_t pts = 0;
  int64_t dts = 0;
  int64_t pos = -1;  // byte offset in the file, -1 unknown
  bool key = false;
};

struct VideoIndex {
  int stream_index = -1;
  int time_base_num = 1;
  int time_base_den = 1;
  // Every presented packet of the stream in decode order (packets the container marks as discarded, e.g. before
  // an edit list start, are left out).
  std::vector<VideoPacketEntry> packets;
  // False when timestamps are missing or repeated; frames are then numbered in decoder output order and random
  // access decodes from the start.
  bool timestamps_valid = true;
  // True when the packet scan stopped at a read error (truncated or damaged file); `damage` says where.
  bool damaged = false;
  std::string damage;

  // Derived by Finalize(): frame f (presentation order) has pts frame_pts[f] and is coded in packet frame_packet[f];
  // keyframe_packets lists key packets in decode order; frame_seek_key[f] is the entry of keyframe_packets to seek to
  // for f (the latest keyframe presented at or before f).
  std::vector<int64_t> frame_pts;
  std::vector<int32_t> frame_packet;
  std::vector<int32_t> keyframe_packets;
  std::vector<int32_t> frame_seek_key;
  std::vector<int32_t> keyframe_frames;  // presentation indices of the keyframes, ascending
  std::vector<int32_t> packets_by_pos;   // packet numbers sorted by byte offset (empty when offsets repeat)

  int64_t frame_count() const { return static_cast<int64_t>(frame_pts.size()); }
  // Presentation index of the frame with timestamp `pts`, or -1.
  int64_t FrameOfPts(int64_t pts) const;
  // Decode-order number of the packet at byte offset `pos`, or -1 (also when offsets are not unique).
  int64_t PacketOfPos(int64_t pos) const;
  // Fills the derived tables from `packets`; sets timestamps_valid.
  void Finalize();
};

// Reads every packet of `stream_index` (the demuxer must be freshly opened); a read error ends the scan with
// `damaged` set. Leaves the demuxer at the end of the file.
StatusOr<VideoIndex> BuildVideoIndex(AVFormatContext* format, int stream_index, bool codec_reorders);

// Where the index of `video_path` is cached by default: never beside the video (recordings and shared data
// folders belong to someone else), but in the user's cache folder, $TWINLABEL_CACHE_DIR or
// $XDG_CACHE_HOME/twinlabel or ~/.cache/twinlabel (the system temp folder when none is set), under
// video-index/<file name>-<hash of the absolute path>.twinlabel-index.
std::string DefaultVideoIndexCachePath(const std::string& video_path);

// The index cached at `cache_path` if it was written for this exact file (same size and modification time).
StatusOr<VideoIndex> LoadVideoIndex(const std::string& cache_path, const std::string& video_path, int stream_index);
// Writes the cache (atomically: temp file + rename), creating its folder. Fails quietly with a Status when the
// folder cannot be written.
Status SaveVideoIndex(const VideoIndex& index, const std::string& cache_path, const std::string& video_path);

}  // namespace twinlabel
