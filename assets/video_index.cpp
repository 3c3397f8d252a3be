#include "assets/video_index.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <unistd.h>

#include "assets/user_cache.h"
#include "assets/video_ffmpeg_util.h"

namespace twinlabel {
namespace {

constexpr char kMagic[8] = {'T', 'L', 'V', 'I', 'D', 'X', '0', '1'};
constexpr uint32_t kVersion = 1;

struct FileStamp {
  int64_t size = -1;
  int64_t mtime_ns = 0;
};

FileStamp StampOf(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code error;
  FileStamp stamp;
  stamp.size = static_cast<int64_t>(fs::file_size(path, error));
  if (error) return FileStamp{};
  const auto time = fs::last_write_time(path, error);
  if (error) return FileStamp{};
  stamp.mtime_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(time.time_since_epoch()).count();
  return stamp;
}

template <typename T>
void Put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
bool Take(std::istream& in, T* value) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(value), sizeof(T)));
}

// A file cut short reads to a clean EOF in many containers; compare with what the header declares.
void CheckAgainstContainer(const AVFormatContext* format, const AVStream* stream, int64_t packets_seen,
                           VideoIndex* index) {
  if (format->pb != nullptr && format->pb->error < 0) {
    index->damaged = true;
    index->damage = "I/O error: " + internal::AvErrorText(format->pb->error);
    return;
  }
  // One missing sample is common (AVI drop frames); more than that and 1% means the file was cut.
  if (stream->nb_frames > 0 && stream->nb_frames - packets_seen > std::max<int64_t>(1, stream->nb_frames / 100)) {
    index->damaged = true;
    index->damage = "the container lists " + std::to_string(stream->nb_frames) + " frames but only " +
                    std::to_string(packets_seen) + " are readable (truncated file?)";
    return;
  }
  if (!index->timestamps_valid || index->frame_count() < 2) return;
  const double tb = double(index->time_base_num) / index->time_base_den;
  const int64_t n = index->frame_count();
  const double step = double(index->frame_pts[n - 1] - index->frame_pts[0]) * tb / double(n - 1);
  const double covered = double(index->frame_pts[n - 1] - index->frame_pts[0]) * tb + step;
  double declared = -1.0;
  if (stream->duration > 0 && stream->duration != AV_NOPTS_VALUE) {
    declared = double(stream->duration) * av_q2d(stream->time_base);
  } else if (format->nb_streams == 1 && format->duration > 0 && format->duration != AV_NOPTS_VALUE) {
    declared = double(format->duration) / AV_TIME_BASE;
  }
  if (declared > covered + 2.0 * step && declared > covered * 1.01) {
    index->damaged = true;
    char text[160];
    std::snprintf(text, sizeof(text), "the container declares %.3f s of video but frames stop at %.3f s "
                  "(truncated file?)", declared, covered);
    index->damage = text;
  }
}

}  // namespace

int64_t VideoIndex::FrameOfPts(int64_t pts) const {
  auto it = std::lower_bound(frame_pts.begin(), frame_pts.end(), pts);
  if (it == frame_pts.end() || *it != pts) return -1;
  return it - frame_pts.begin();
}

int64_t VideoIndex::PacketOfPos(int64_t pos) const {
  auto it = std::lower_bound(packets_by_pos.begin(), packets_by_pos.end(), pos,
                             [&](int32_t p, int64_t value) { return packets[p].pos < value; });
  if (it == packets_by_pos.end() || packets[*it].pos != pos) return -1;
  return *it;
}

void VideoIndex::Finalize() {
  const int32_t n = static_cast<int32_t>(packets.size());
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (timestamps_valid) {
    std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return packets[a].pts < packets[b].pts; });
    for (int32_t i = 1; i < n; ++i) {
      if (packets[order[i]].pts == packets[order[i - 1]].pts) {
        timestamps_valid = false;  // repeated timestamps cannot identify frames; fall back to output order
        break;
      }
    }
    if (!timestamps_valid) std::iota(order.begin(), order.end(), 0);
  }
  int32_t frames = n;
  if (damaged && timestamps_valid && n > 2) {
    // A cut file can lose the last B-frames before the cut while a later reference frame survives; numbered by
    // sorted timestamp, that frame would take a missing frame's number. Frames end at the first gap in the
    // presentation times (a step above 1.5x the median step): fewer frames, never a frame under a wrong number.
    std::vector<int64_t> steps(static_cast<size_t>(n - 1));
    for (int32_t i = 1; i < n; ++i) steps[static_cast<size_t>(i - 1)] = packets[order[i]].pts - packets[order[i - 1]].pts;
    std::vector<int64_t> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const int64_t median = sorted[sorted.size() / 2];
    for (int32_t i = 1; i < n; ++i) {
      if (2 * steps[static_cast<size_t>(i - 1)] > 3 * median) {
        const std::string note = "; frames after " + std::to_string(i - 1) + " dropped (a gap in the presentation times)";
        if (damage.find(note) == std::string::npos) damage += note;  // Finalize runs again on a cached index
        frames = i;
        break;
      }
    }
  }
  order.resize(static_cast<size_t>(frames));
  frame_pts.resize(frames);
  frame_packet = order;
  for (int32_t f = 0; f < frames; ++f) frame_pts[f] = timestamps_valid ? packets[order[f]].pts : f;
  keyframe_packets.clear();
  for (int32_t p = 0; p < n; ++p)
    if (packets[p].key) keyframe_packets.push_back(p);
  if (keyframe_packets.empty() && n > 0) keyframe_packets.push_back(0);  // treat the first packet as the entry
  // Keyframes sorted by presentation time; for each frame, the latest keyframe presented at or before it.
  std::vector<int32_t> keys(keyframe_packets.size());
  std::iota(keys.begin(), keys.end(), 0);
  auto key_pts = [&](int32_t k) { return timestamps_valid ? packets[keyframe_packets[k]].pts : keyframe_packets[k]; };
  std::sort(keys.begin(), keys.end(), [&](int32_t a, int32_t b) { return key_pts(a) < key_pts(b); });
  frame_seek_key.assign(frames, 0);
  keyframe_frames.clear();
  size_t next = 0;
  int32_t current = keys.empty() ? 0 : keys[0];
  for (int32_t f = 0; f < frames; ++f) {
    while (next < keys.size() && key_pts(keys[next]) <= frame_pts[f]) current = keys[next++];
    frame_seek_key[f] = current;
  }
  for (int32_t k : keys) {
    const int64_t frame = FrameOfPts(key_pts(k));
    if (frame >= 0) keyframe_frames.push_back(static_cast<int32_t>(frame));
  }
  std::sort(keyframe_frames.begin(), keyframe_frames.end());
  packets_by_pos.clear();
  bool positions_known = true;
  for (const auto& packet : packets) positions_known = positions_known && packet.pos >= 0;
  if (positions_known) {
    packets_by_pos.resize(n);
    std::iota(packets_by_pos.begin(), packets_by_pos.end(), 0);
    std::sort(packets_by_pos.begin(), packets_by_pos.end(),
              [&](int32_t a, int32_t b) { return packets[a].pos < packets[b].pos; });
    for (int32_t i = 1; i < n; ++i) {
      if (packets[packets_by_pos[i]].pos == packets[packets_by_pos[i - 1]].pos) {
        packets_by_pos.clear();
        break;
      }
    }
  }
}

StatusOr<VideoIndex> BuildVideoIndex(AVFormatContext* format, int stream_index, bool codec_reorders) {
  VideoIndex index;
  index.stream_index = stream_index;
  const AVStream* stream = format->streams[stream_index];
  index.time_base_num = stream->time_base.num;
  index.time_base_den = stream->time_base.den;
  AVPacket* packet = av_packet_alloc();
  if (packet == nullptr) return Status::Error("out of memory");
  bool missing_pts = false;
  int64_t packets_seen = 0;  // including discarded ones, to compare with the container's sample count
  while (true) {
    const int ret = av_read_frame(format, packet);
    if (ret == AVERROR_EOF) break;
    if (ret < 0) {
      index.damaged = true;
      index.damage = "read error after " + std::to_string(index.packets.size()) + " packets: " +
                     internal::AvErrorText(ret);
      break;
    }
    if (packet->stream_index != stream_index) {
      av_packet_unref(packet);
      continue;
    }
    if (packet->flags & AV_PKT_FLAG_CORRUPT) {
      index.damaged = true;
      index.damage = "packet " + std::to_string(index.packets.size()) + " is incomplete (truncated file?)";
      av_packet_unref(packet);
      break;
    }
    ++packets_seen;
    if (!(packet->flags & AV_PKT_FLAG_DISCARD) && packet->size > 0) {
      VideoPacketEntry entry;
      entry.dts = packet->dts;
      entry.pts = packet->pts;
      if (entry.pts == AV_NOPTS_VALUE) {
        if (entry.dts != AV_NOPTS_VALUE && !codec_reorders) {
          entry.pts = entry.dts;
        } else {
          missing_pts = true;
        }
      }
      entry.pos = packet->pos;
      entry.key = (packet->flags & AV_PKT_FLAG_KEY) != 0;
      index.packets.push_back(entry);
    }
    av_packet_unref(packet);
  }
  av_packet_free(&packet);
  index.timestamps_valid = !missing_pts;
  index.Finalize();
  if (!index.damaged) CheckAgainstContainer(format, stream, packets_seen, &index);
  return index;
}

StatusOr<VideoIndex> LoadVideoIndex(const std::string& cache_path, const std::string& video_path, int stream_index) {
  std::ifstream in(cache_path, std::ios::binary);
  if (!in) return Status::Error("no index cache");
  char magic[8];
  uint32_t version = 0;
  FileStamp stamp;
  VideoIndex index;
  uint8_t flags = 0;
  int64_t count = 0;
  if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0 || !Take(in, &version) || version != kVersion ||
      !Take(in, &stamp.size) || !Take(in, &stamp.mtime_ns) || !Take(in, &index.stream_index) ||
      !Take(in, &index.time_base_num) || !Take(in, &index.time_base_den) || !Take(in, &flags) ||
      !Take(in, &count) || count < 0 || count > (int64_t(1) << 31)) {
    return Status::Error("index cache is unreadable or from another version");
  }
  const FileStamp current = StampOf(video_path);
  if (current.size != stamp.size || current.mtime_ns != stamp.mtime_ns || index.stream_index != stream_index) {
    return Status::Error("index cache is stale");
  }
  index.timestamps_valid = (flags & 1) != 0;
  index.damaged = (flags & 2) != 0;
  index.packets.resize(static_cast<size_t>(count));
  for (auto& entry : index.packets) {
    uint8_t key = 0;
    if (!Take(in, &entry.pts) || !Take(in, &entry.dts) || !Take(in, &entry.pos) || !Take(in, &key)) {
      return Status::Error("index cache is truncated");
    }
    entry.key = key != 0;
  }
  uint32_t damage_size = 0;
  if (Take(in, &damage_size) && damage_size < 4096) {
    index.damage.resize(damage_size);
    in.read(index.damage.data(), damage_size);
  }
  index.Finalize();
  return index;
}

std::string DefaultVideoIndexCachePath(const std::string& video_path) {
  return UserCacheFile(video_path, "video-index", ".twinlabel-index");
}

Status SaveVideoIndex(const VideoIndex& index, const std::string& cache_path, const std::string& video_path) {
  const FileStamp stamp = StampOf(video_path);
  if (stamp.size < 0) return Status::Error("cannot stat " + video_path);
  if (const std::filesystem::path folder = std::filesystem::path(cache_path).parent_path(); !folder.empty()) {
    std::error_code ignored;
    std::filesystem::create_directories(folder, ignored);
  }
  const std::string temp_path = cache_path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(temp_path, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error("cannot write the index cache " + cache_path);
    out.write(kMagic, 8);
    Put(out, kVersion);
    Put(out, stamp.size);
    Put(out, stamp.mtime_ns);
    Put(out, index.stream_index);
    Put(out, index.time_base_num);
    Put(out, index.time_base_den);
    Put(out, static_cast<uint8_t>((index.timestamps_valid ? 1 : 0) | (index.damaged ? 2 : 0)));
    Put(out, static_cast<int64_t>(index.packets.size()));
    for (const auto& entry : index.packets) {
      Put(out, entry.pts);
      Put(out, entry.dts);
      Put(out, entry.pos);
      Put(out, static_cast<uint8_t>(entry.key ? 1 : 0));
    }
    Put(out, static_cast<uint32_t>(index.damage.size()));
    out.write(index.damage.data(), static_cast<std::streamsize>(index.damage.size()));
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temp_path, ignored);
      return Status::Error("cannot write the index cache " + cache_path);
    }
  }
  std::error_code error;
  std::filesystem::rename(temp_path, cache_path, error);
  if (error) {
    std::filesystem::remove(temp_path, error);
    return Status::Error("cannot write the index cache " + cache_path);
  }
  return Status::Ok();
}

}  // namespace twinlabel
