#include "assets/video_ffmpeg_source.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "assets/frame_cache.h"
#include "assets/video_codec_traits.h"
#include "assets/video_ffmpeg_util.h"
#include "assets/video_frame_convert.h"
#include "assets/video_index.h"

namespace twinlabel::internal {
namespace {

class FfmpegVideoSource final : public VideoSource {
 public:
  explicit FfmpegVideoSource(const VideoOpenOptions& options)
      : options_(options), converter_(options.grey), cache_(options.cache_bytes) {}

  ~FfmpegVideoSource() override {
    StopPrefetch();
    av_frame_free(&frame_);
    av_packet_free(&packet_);
    avcodec_free_context(&decoder_);
    avformat_close_input(&format_);
  }

  Status Init(const std::string& path) {
    path_ = path;
    AVDictionary* demux_options = nullptr;
    int ret = avformat_open_input(&format_, path.c_str(), nullptr, &demux_options);
    av_dict_free(&demux_options);
    if (ret < 0) return Status::Error("cannot open video: " + AvErrorText(ret));
    ret = avformat_find_stream_info(format_, nullptr);
    if (ret < 0) return Status::Error("cannot read stream information: " + AvErrorText(ret));
    const AVCodec* codec = nullptr;
    stream_index_ = av_find_best_stream(format_, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (stream_index_ < 0 || codec == nullptr) return Status::Error("no decodable video stream");
    stream_ = format_->streams[stream_index_];
    for (unsigned i = 0; i < format_->nb_streams; ++i)
      if (static_cast<int>(i) != stream_index_) format_->streams[i]->discard = AVDISCARD_ALL;
    decoder_ = avcodec_alloc_context3(codec);
    if (decoder_ == nullptr) return Status::Error("out of memory allocating the decoder");
    ret = avcodec_parameters_to_context(decoder_, stream_->codecpar);
    if (ret < 0) return Status::Error("bad codec parameters: " + AvErrorText(ret));
    decoder_->thread_count = options_.decode_threads;
    decoder_->thread_type = FrameThreadingIsExact(stream_->codecpar->codec_id) ? FF_THREAD_FRAME | FF_THREAD_SLICE
                                                                               : FF_THREAD_SLICE;
    decoder_->pkt_timebase = stream_->time_base;
    skip_supported_ = CanSkipNonReference(stream_->codecpar->codec_id);
    ret = avcodec_open2(decoder_, codec, nullptr);
    if (ret < 0) return Status::Error(std::string("cannot open the ") + codec->name + " decoder: " + AvErrorText(ret));
    frame_ = av_frame_alloc();
    packet_ = av_packet_alloc();
    if (frame_ == nullptr || packet_ == nullptr) return Status::Error("out of memory");

    const bool reorders = stream_->codecpar->video_delay > 0 || decoder_->has_b_frames > 0;
    const std::string cache_path =
        options_.index_cache_path.empty() ? DefaultVideoIndexCachePath(path) : options_.index_cache_path;
    bool loaded = false;
    if (options_.use_index_cache) {
      auto cached = LoadVideoIndex(cache_path, path, stream_index_);
      if (cached.ok()) {
        index_ = std::move(cached).value();
        loaded = true;
      }
    }
    if (!loaded) {
      auto built = BuildVideoIndex(format_, stream_index_, reorders);
      if (!built.ok()) return built.status();
      index_ = std::move(built).value();
      // Best effort: without the cache file the next open builds the index again.
      if (options_.use_index_cache) (void)SaveVideoIndex(index_, cache_path, path);
    }
    index_from_cache_ = loaded;
    if (index_.frame_count() == 0) {
      return Status::Error(index_.damaged ? "no readable video frames (" + index_.damage + ")"
                                          : "the video stream has no frames");
    }
    FillInfo();
    needs_seek_ = true;  // the index scan left the demuxer at the end
    if (options_.prefetch) prefetch_thread_ = std::thread([this] { PrefetchLoop(); });
    return Status::Ok();
  }

  const VideoInfo& info() const override { return info_; }

  StatusOr<cv::Mat> Frame(int64_t index) override {
    if (index < 0 || index >= index_.frame_count()) {
      std::string message = "frame " + std::to_string(index) + " is out of range: the video has " +
                            std::to_string(index_.frame_count()) + " decodable frames (0-" +
                            std::to_string(index_.frame_count() - 1) + ")";
      if (index_.damaged && index >= index_.frame_count()) message += "; the file is damaged or truncated after "
                                                                      "that (" + index_.damage + ")";
      return Status::Error(message);
    }
    std::unique_lock<std::mutex> lock(mutex_);
    ++request_serial_;
    // A jump (not a step to a neighbour) may skip the non-reference frames before its target; a step decodes and
    // caches them all, since stepping on in either direction asks for them next.
    const bool jump = last_request_ < 0 || index > last_request_ + 1 || index < last_request_ - 1;
    StatusOr<FramePtr> decoded = Fetch(index, jump && options_.skip_nonref_on_jump);
    if (!decoded.ok()) return decoded.status();
    cv::Mat bgr;
    Status status = converter_.Convert(decoded->get(), &bgr);
    if (!status.ok()) return status;
    last_request_ = index;
    lock.unlock();
    prefetch_wake_.notify_one();
    return bgr;
  }

  VideoSourceStats stats() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    VideoSourceStats stats;
    stats.frames_decoded = frames_decoded_;
    stats.seeks = seeks_;
    stats.cache_hits = cache_.stats().hits;
    stats.cache_misses = cache_.stats().misses;
    stats.cache_bytes = cache_.stats().bytes;
    stats.index_from_cache = index_from_cache_;
    return stats;
  }

 private:
  enum class Outcome { kFound, kPassed, kEnd };

  void FillInfo() {
    info_.width = stream_->codecpar->width;
    info_.height = stream_->codecpar->height;
    info_.codec = avcodec_get_name(stream_->codecpar->codec_id);
    info_.container = format_->iformat->name;
    info_.frame_count = index_.frame_count();
    info_.damage = index_.damaged ? index_.damage : std::string();
    info_.num_keyframes = static_cast<int>(index_.keyframe_packets.size());
    const double tb = double(index_.time_base_num) / index_.time_base_den;
    info_.frame_times_s.resize(static_cast<size_t>(index_.frame_count()));
    const AVRational avg = stream_->avg_frame_rate.num > 0 ? stream_->avg_frame_rate : stream_->r_frame_rate;
    const double nominal_fps = avg.num > 0 && avg.den > 0 ? av_q2d(avg) : 25.0;
    if (index_.timestamps_valid) {
      for (int64_t f = 0; f < index_.frame_count(); ++f)
        info_.frame_times_s[f] = double(index_.frame_pts[f] - index_.frame_pts[0]) * tb;
    } else {
      for (int64_t f = 0; f < index_.frame_count(); ++f) info_.frame_times_s[f] = double(f) / nominal_fps;
    }
    const int64_t n = index_.frame_count();
    if (n >= 2 && info_.frame_times_s.back() > 0.0) {
      info_.fps = double(n - 1) / info_.frame_times_s.back();
    } else {
      info_.fps = nominal_fps;
    }
    if (index_.timestamps_valid && n >= 3) {
      int64_t min_step = INT64_MAX, max_step = 0;
      for (int64_t f = 1; f < n; ++f) {
        const int64_t step = index_.frame_pts[f] - index_.frame_pts[f - 1];
        min_step = std::min(min_step, step);
        max_step = std::max(max_step, step);
      }
      // Rounding to the time base may jitter a step by a tick; anything beyond 2 ticks and 1% is real VFR.
      info_.variable_frame_rate = max_step - min_step > 2 && double(max_step - min_step) > 0.01 * double(max_step);
    }
    // Constant rate: report the container's exact rational (25, not 24.999999999999996) when it agrees.
    if (!info_.variable_frame_rate && std::abs(info_.fps - nominal_fps) < 1e-3 * nominal_fps) info_.fps = nominal_fps;
    const auto& keys = index_.keyframe_frames;
    int max_gop = keys.empty() ? static_cast<int>(n) : static_cast<int>(keys.front());
    for (size_t k = 1; k < keys.size(); ++k) max_gop = std::max(max_gop, keys[k] - keys[k - 1]);
    if (!keys.empty()) max_gop = std::max(max_gop, static_cast<int>(n - keys.back()));
    info_.max_gop = std::max(max_gop, 1);
  }

  // Decoded frame `target` from the cache or the decoder; with `skip_nonref`, the first attempt drops the
  // non-reference frames shown before the target (they are then neither converted nor cached). Caller holds mutex_.
  StatusOr<FramePtr> Fetch(int64_t target, bool skip_nonref = false) {
    if (auto hit = cache_.Get(target)) return *hit;
    if (damaged_frames_.count(target)) return Status::Error("frame " + std::to_string(target) + " is damaged");
    if (!index_.timestamps_valid) return FetchByOrder(target);
    const int32_t wanted_key = index_.frame_seek_key[target];
    // Seek to the keyframe presented at or before the target; if the target does not come out (open GOP, a
    // demuxer landing late), retry from the two keyframes before it, then from the start.
    std::vector<int32_t> attempts = {wanted_key};
    if (wanted_key >= 1) attempts.push_back(wanted_key - 1);
    if (wanted_key >= 2) attempts.push_back(wanted_key - 2);
    if (wanted_key >= 3) attempts.push_back(-1);
    for (size_t attempt = 0; attempt < attempts.size(); ++attempt) {
      const int32_t key = attempts[attempt];
      bool seeked = false;
      if (attempt > 0 || !CanContinueTo(target)) {
        Status status = key >= 0 ? SeekToKey(key) : SeekToStart();
        if (!status.ok()) continue;
        ++seeks_;
        seeked = true;
      }
      // Only a jump that seeks skips: decoding on from where the decoder is (playback that drops a frame or two)
      // caches every frame, so the prefetch of the previous frame finds it. Retries decode everything: a stream
      // that misbehaves after a seek gets the plain path.
      const bool skip = skip_nonref && seeked && attempt == 0 && skip_supported_;
      skip_before_pts_ = skip ? index_.frame_pts[target] : AV_NOPTS_VALUE;
      StatusOr<Outcome> outcome = DecodeUntil(target);
      skip_before_pts_ = AV_NOPTS_VALUE;
      if (!outcome.ok()) return outcome.status();
      if (*outcome == Outcome::kFound) {
        if (damaged_frames_.count(target)) break;
        return found_;
      }
      needs_seek_ = true;
    }
    if (damaged_frames_.count(target)) {
      return Status::Error("frame " + std::to_string(target) + " is damaged (the decoder reported errors)");
    }
    return Status::Error("frame " + std::to_string(target) + " could not be decoded" +
                         (index_.damaged ? " (the file is damaged: " + index_.damage + ")" : ""));
  }

  // Frames numbered by decoder output order from the start (files without usable timestamps).
  StatusOr<FramePtr> FetchByOrder(int64_t target) {
    if (needs_seek_ || last_output_ >= target) {
      Status status = SeekToStart();
      if (!status.ok()) return status;
    }
    StatusOr<Outcome> outcome = DecodeUntil(target);
    if (!outcome.ok()) return outcome.status();
    if (*outcome == Outcome::kFound && !damaged_frames_.count(target)) return found_;
    return Status::Error("frame " + std::to_string(target) + " could not be decoded");
  }

  // Whether decoding on from the current state reaches `target` without a seek.
  bool CanContinueTo(int64_t target) const {
    if (needs_seek_ || last_output_ >= target) return false;
    const int32_t key_packet = index_.keyframe_packets[index_.frame_seek_key[target]];
    return key_packet >= first_fed_packet_ && key_packet <= last_fed_packet_ + 1 && first_fed_packet_ >= 0;
  }

  Status SeekToKey(int32_t key) {
    const VideoPacketEntry& entry = index_.packets[index_.keyframe_packets[key]];
    const int64_t timestamp = entry.dts != AV_NOPTS_VALUE ? entry.dts : entry.pts;
    int ret = av_seek_frame(format_, stream_index_, timestamp, AVSEEK_FLAG_BACKWARD);
    if (ret < 0 && entry.pos >= 0 && !(format_->iformat->flags & AVFMT_NO_BYTE_SEEK)) {
      ret = av_seek_frame(format_, stream_index_, entry.pos, AVSEEK_FLAG_BYTE);
    }
    if (ret < 0) return Status::Error("seek failed: " + AvErrorText(ret));
    ResetDecoder();
    first_key_packet_ = index_.keyframe_packets[key];
    return Status::Ok();
  }

  Status SeekToStart() {
    int ret = avformat_seek_file(format_, stream_index_, INT64_MIN, INT64_MIN, INT64_MIN, AVSEEK_FLAG_BACKWARD);
    if (ret < 0) ret = av_seek_frame(format_, stream_index_, 0, AVSEEK_FLAG_BYTE);
    if (ret < 0) return Status::Error("cannot rewind the video: " + AvErrorText(ret));
    ResetDecoder();
    return Status::Ok();
  }

  void ResetDecoder() {
    avcodec_flush_buffers(decoder_);
    needs_seek_ = false;
    at_eof_ = false;
    waiting_for_key_ = true;
    first_fed_packet_ = -1;
    last_fed_packet_ = -1;
    start_pts_ = AV_NOPTS_VALUE;
    last_output_ = -1;
    output_count_ = 0;
    previous_packet_ = -1;
    first_key_packet_ = -1;
  }

  // Decodes forward until `target` is output (kFound), a later frame is output first (kPassed), or the stream
  // ends. Every accepted frame goes into the cache. Reads are bounded by the index.
  StatusOr<Outcome> DecodeUntil(int64_t target) {
    const int64_t packet_budget = int64_t(info_.max_gop) * 3 + 64 + (index_.frame_packet[target] -
                                  std::max<int64_t>(first_fed_packet_, 0));
    int64_t packets_read = 0;
    while (true) {
      // Drain what the decoder has.
      while (true) {
        const int ret = avcodec_receive_frame(decoder_, frame_);
        if (ret == AVERROR(EAGAIN)) break;
        if (ret == AVERROR_EOF) {
          needs_seek_ = true;
          return Outcome::kEnd;
        }
        if (ret < 0) return Status::Error("decoding failed: " + AvErrorText(ret));
        const int64_t f = Accept(frame_, target);
        av_frame_unref(frame_);
        if (f < 0) continue;
        if (f == target) return Outcome::kFound;
        if (f > target) return Outcome::kPassed;
      }
      if (at_eof_) {
        needs_seek_ = true;
        return Outcome::kEnd;
      }
      if (++packets_read > std::max<int64_t>(packet_budget, 256)) {
        needs_seek_ = true;
        return Outcome::kPassed;
      }
      const int ret = av_read_frame(format_, packet_);
      if (ret < 0) {
        at_eof_ = true;
        avcodec_send_packet(decoder_, nullptr);  // drain the reordering delay
        continue;
      }
      if (packet_->stream_index != stream_index_) {
        av_packet_unref(packet_);
        continue;
      }
      // Identify the packet in the index (by timestamp, else byte position, else as the successor of the last
      // one) and stamp it with the index's pts, so the decoded frame maps to exactly one frame number. Demuxers
      // such as Ogg give no timestamps to some packets right after a seek.
      int64_t number = -1;
      if (index_.timestamps_valid) {
        if (packet_->pts != AV_NOPTS_VALUE) number = PacketNumberOfPts(packet_->pts);
        if (number < 0 && packet_->pts == AV_NOPTS_VALUE && packet_->pos >= 0) number = index_.PacketOfPos(packet_->pos);
        if (number < 0 && packet_->pts == AV_NOPTS_VALUE && previous_packet_ >= 0 &&
            previous_packet_ + 1 < static_cast<int64_t>(index_.packets.size())) {
          number = previous_packet_ + 1;
        }
        packet_->pts = number >= 0 ? index_.packets[number].pts : AV_NOPTS_VALUE;
      }
      previous_packet_ = number;
      const bool key = (packet_->flags & AV_PKT_FLAG_KEY) != 0 || (number >= 0 && index_.packets[number].key);
      if (waiting_for_key_ && index_.timestamps_valid) {
        // A demuxer may land a keyframe early: the mp4 demuxer seeks by a timestamp shifted by the B-frame delay,
        // so a seek to the second GOP's key lands on the first. Packets before the wanted key are read, not decoded.
        if (!key || number < 0 || number < first_key_packet_) {
          av_packet_unref(packet_);
          continue;
        }
        start_pts_ = packet_->pts;
      }
      waiting_for_key_ = false;
      if (number >= 0) {
        if (first_fed_packet_ < 0) first_fed_packet_ = static_cast<int32_t>(number);
        last_fed_packet_ = std::max<int32_t>(last_fed_packet_, static_cast<int32_t>(number));
      }
      // Per packet: frame threads copy skip_frame from the user's context when the packet is submitted.
      decoder_->skip_frame = skip_before_pts_ != AV_NOPTS_VALUE && number >= 0 && packet_->pts < skip_before_pts_
                                 ? AVDISCARD_NONREF
                                 : AVDISCARD_DEFAULT;
      const int send = avcodec_send_packet(decoder_, packet_);
      av_packet_unref(packet_);
      if (send < 0 && send != AVERROR(EAGAIN) && send != AVERROR_INVALIDDATA) {
        // Damaged data: keep going, the frames it produces are flagged or missing.
        ++decode_errors_;
      }
    }
  }

  // Maps a decoded frame to its index; caches it. Returns -1 for frames that are not trustworthy after the seek
  // (leading pictures of an open GOP) or not in the index.
  int64_t Accept(const AVFrame* frame, int64_t target) {
    int64_t f = -1;
    if (index_.timestamps_valid) {
      const int64_t pts = frame->pts;  // stamped from the index when the packet was sent
      if (pts == AV_NOPTS_VALUE) return -1;
      if (start_pts_ != AV_NOPTS_VALUE && pts < start_pts_) return -1;
      f = index_.FrameOfPts(pts);
    } else {
      f = output_count_++;
    }
    if (f < 0 || f >= index_.frame_count()) return -1;
    last_output_ = std::max(last_output_, f);
    if ((frame->flags & AV_FRAME_FLAG_CORRUPT) || frame->decode_error_flags != 0) {
      damaged_frames_.insert(f);
      return f;
    }
    ++frames_decoded_;
    FramePtr ref = MakeFrameRef(frame);
    if (f == target) found_ = ref;
    if (!cache_.Contains(f)) cache_.Put(f, std::move(ref), FrameBytes(frame));
    return f;
  }

  // Decode-order number of a demuxed packet, by its timestamp (or -1).
  int64_t PacketNumberOfPts(int64_t pts) const {
    const int64_t f = index_.FrameOfPts(pts);
    return f < 0 ? -1 : index_.frame_packet[f];
  }

  void PrefetchLoop() {
    std::unique_lock<std::mutex> lock(mutex_);
    int64_t handled = -1;
    while (!stop_prefetch_) {
      prefetch_wake_.wait(lock, [&] { return stop_prefetch_ || request_serial_ != handled; });
      if (stop_prefetch_) break;
      handled = request_serial_;
      const int64_t center = last_request_;
      const int64_t ahead = options_.prefetch_ahead;
      for (int64_t f = center + 1; f <= center + ahead && f < index_.frame_count(); ++f) {
        if (stop_prefetch_ || request_serial_ != handled) break;  // a new request: restart around it
        if (cache_.Contains(f)) continue;
        // Prefetch only warms the cache: a frame that fails to decode fails again, with its message, when asked for.
        (void)Fetch(f);
        // Let a waiting Frame() call in between frames.
        lock.unlock();
        std::this_thread::yield();
        lock.lock();
      }
      if (!stop_prefetch_ && request_serial_ == handled && center > 0 && !cache_.Contains(center - 1)) {
        // Stepping back decodes the previous GOP once; it is cached whole (errors: as above, at the real request).
        (void)Fetch(center - 1);
      }
    }
  }

  void StopPrefetch() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_prefetch_ = true;
    }
    prefetch_wake_.notify_all();
    if (prefetch_thread_.joinable()) prefetch_thread_.join();
  }

  VideoOpenOptions options_;
  std::string path_;
  VideoInfo info_;
  VideoIndex index_;
  bool index_from_cache_ = false;

  mutable std::mutex mutex_;
  AVFormatContext* format_ = nullptr;
  AVStream* stream_ = nullptr;
  int stream_index_ = -1;
  AVCodecContext* decoder_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  BgrConverter converter_;
  LruByteCache<FramePtr> cache_;
  std::set<int64_t> damaged_frames_;

  bool needs_seek_ = true;
  bool at_eof_ = false;
  bool waiting_for_key_ = true;
  int32_t first_fed_packet_ = -1;
  int32_t last_fed_packet_ = -1;
  int64_t start_pts_ = AV_NOPTS_VALUE;
  int64_t last_output_ = -1;
  int64_t previous_packet_ = -1;
  int32_t first_key_packet_ = -1;  // after SeekToKey: decoding starts at this packet (the key), not before
  int64_t output_count_ = 0;
  int64_t decode_errors_ = 0;
  int64_t seeks_ = 0;
  int64_t frames_decoded_ = 0;
  bool skip_supported_ = false;
  int64_t skip_before_pts_ = AV_NOPTS_VALUE;  // packets shown before this pts are sent with AVDISCARD_NONREF
  FramePtr found_;  // the frame DecodeUntil was asked for (kept even when the cache is too small)

  std::thread prefetch_thread_;
  std::condition_variable prefetch_wake_;
  bool stop_prefetch_ = false;
  int64_t request_serial_ = 0;
  int64_t last_request_ = -1;
};

}  // namespace

StatusOr<std::unique_ptr<VideoSource>> OpenFfmpegVideoSource(const std::string& path,
                                                             const VideoOpenOptions& options) {
  QuietFfmpegLogs();
  auto source = std::make_unique<FfmpegVideoSource>(options);
  Status status = source->Init(path);
  if (!status.ok()) return status.WithContext(path);
  return std::unique_ptr<VideoSource>(std::move(source));
}

}  // namespace twinlabel::internal
