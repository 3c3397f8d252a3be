#include "assets/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <opencv2/core.hpp>

#include "assets/video_ffmpeg_util.h"

namespace twinlabel {
namespace {

using internal::AvErrorText;

class FfmpegVideoWriter final : public VideoWriter {
 public:
  ~FfmpegVideoWriter() override {
    // A destructor cannot report: callers that care call Close() themselves and check it.
    if (!closed_) (void)Close();
    Release();
  }

  Status Init(const std::string& path, int width, int height, const VideoWriterOptions& options) {
    width_ = width;
    height_ = height;
    path_ = path;
    int ret = avformat_alloc_output_context2(&format_, nullptr, nullptr, path.c_str());
    if (ret < 0 || format_ == nullptr) {
      // Unknown extension: fall back to MP4, the documented container.
      ret = avformat_alloc_output_context2(&format_, nullptr, "mp4", path.c_str());
      if (ret < 0 || format_ == nullptr) return Status::Error("cannot create an MP4 container: " + AvErrorText(ret));
    }
    const AVCodec* codec = nullptr;
    if (!options.encoder.empty()) codec = avcodec_find_encoder_by_name(options.encoder.c_str());
    if (codec == nullptr) codec = avcodec_find_encoder_by_name("libx264");
    if (codec == nullptr) codec = avcodec_find_encoder(AV_CODEC_ID_H264);
    if (codec == nullptr) return Status::Error("no H.264 encoder in this FFmpeg build (install libx264)");
    encoder_name_ = codec->name;

    stream_ = avformat_new_stream(format_, nullptr);
    if (stream_ == nullptr) return Status::Error("cannot add a video stream");
    context_ = avcodec_alloc_context3(codec);
    if (context_ == nullptr) return Status::Error("out of memory allocating the encoder");
    const AVRational frame_rate = av_d2q(options.fps, 1001000);
    context_->width = width;
    context_->height = height;
    context_->pix_fmt = AV_PIX_FMT_YUV420P;
    context_->time_base = av_inv_q(frame_rate);
    context_->framerate = frame_rate;
    context_->gop_size = options.gop;
    context_->keyint_min = std::min(options.gop, 25);
    context_->max_b_frames = options.max_b_frames;
    context_->thread_count = options.threads;
    context_->colorspace = AVCOL_SPC_SMPTE170M;
    context_->color_range = AVCOL_RANGE_MPEG;
    context_->color_primaries = AVCOL_PRI_SMPTE170M;
    context_->color_trc = AVCOL_TRC_SMPTE170M;
    if (format_->oformat->flags & AVFMT_GLOBALHEADER) context_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (encoder_name_ == "libx264") {
      av_opt_set(context_->priv_data, "preset", options.preset.c_str(), 0);
      av_opt_set(context_->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
      // Exact keyframe interval: no scene-cut keyframes, so GOP tests are deterministic.
      std::string params = "scenecut=0";
      if (options.max_b_frames == 0) params += ":bframes=0";
      if (options.open_gop) params += ":open-gop=1";
      av_opt_set(context_->priv_data, "x264-params", params.c_str(), 0);
    } else {
      context_->bit_rate = int64_t(width) * height * 4;  // generous fallback when CRF is unavailable
    }
    ret = avcodec_open2(context_, codec, nullptr);
    if (ret < 0) return Status::Error("cannot open encoder " + encoder_name_ + ": " + AvErrorText(ret));
    ret = avcodec_parameters_from_context(stream_->codecpar, context_);
    if (ret < 0) return Status::Error("cannot copy encoder parameters: " + AvErrorText(ret));
    stream_->time_base = context_->time_base;
    stream_->avg_frame_rate = frame_rate;

    if (!(format_->oformat->flags & AVFMT_NOFILE)) {
      ret = avio_open(&format_->pb, path.c_str(), AVIO_FLAG_WRITE);
      if (ret < 0) return Status::Error("cannot write " + path + ": " + AvErrorText(ret));
    }
    AVDictionary* muxer_options = nullptr;
    if (options.faststart) av_dict_set(&muxer_options, "movflags", "+faststart", 0);
    ret = avformat_write_header(format_, &muxer_options);
    av_dict_free(&muxer_options);
    if (ret < 0) return Status::Error("cannot write the container header: " + AvErrorText(ret));
    header_written_ = true;

    frame_ = av_frame_alloc();
    packet_ = av_packet_alloc();
    if (frame_ == nullptr || packet_ == nullptr) return Status::Error("out of memory allocating frames");
    frame_->format = AV_PIX_FMT_YUV420P;
    frame_->width = width;
    frame_->height = height;
    ret = av_frame_get_buffer(frame_, 0);
    if (ret < 0) return Status::Error("cannot allocate a frame buffer: " + AvErrorText(ret));
    scaler_ = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P,
                             SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP, nullptr, nullptr, nullptr);
    if (scaler_ == nullptr) return Status::Error("cannot create the BGR to YUV converter");
    const int* coefficients = sws_getCoefficients(SWS_CS_ITU601);
    sws_setColorspaceDetails(scaler_, coefficients, 1, coefficients, 0, 0, 1 << 16, 1 << 16);
    return Status::Ok();
  }

  Status Write(const cv::Mat& bgr) override {
    if (closed_) return Status::Error("the video writer is closed");
    if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.cols != width_ || bgr.rows != height_) {
      return Status::Error("expected an 8-bit BGR frame of " + std::to_string(width_) + "x" +
                           std::to_string(height_) + ", got " + std::to_string(bgr.cols) + "x" +
                           std::to_string(bgr.rows) + " with " + std::to_string(bgr.channels()) + " channels");
    }
    int ret = av_frame_make_writable(frame_);
    if (ret < 0) return Status::Error("cannot reuse the frame buffer: " + AvErrorText(ret));
    const uint8_t* src[1] = {bgr.data};
    const int src_stride[1] = {static_cast<int>(bgr.step[0])};
    sws_scale(scaler_, src, src_stride, 0, height_, frame_->data, frame_->linesize);
    frame_->pts = next_pts_++;
    return SendAndDrain(frame_);
  }

  Status Close() override {
    if (closed_) return Status::Ok();
    closed_ = true;
    Status status = Status::Ok();
    if (header_written_ && packet_ != nullptr) status = SendAndDrain(nullptr);
    if (header_written_) {
      const int ret = av_write_trailer(format_);
      if (ret < 0 && status.ok()) status = Status::Error("cannot write the container trailer: " + AvErrorText(ret));
    }
    if (format_ != nullptr && !(format_->oformat->flags & AVFMT_NOFILE) && format_->pb != nullptr) {
      avio_closep(&format_->pb);
    }
    return status.WithContext(path_);
  }

 private:
  Status SendAndDrain(AVFrame* frame) {
    int ret = avcodec_send_frame(context_, frame);
    if (ret < 0) return Status::Error("encoder rejected a frame: " + AvErrorText(ret));
    while (true) {
      ret = avcodec_receive_packet(context_, packet_);
      if (ret == AVERROR(EAGAIN) || ret == AVERROR_EOF) return Status::Ok();
      if (ret < 0) return Status::Error("encoding failed: " + AvErrorText(ret));
      av_packet_rescale_ts(packet_, context_->time_base, stream_->time_base);
      packet_->stream_index = stream_->index;
      ret = av_interleaved_write_frame(format_, packet_);
      if (ret < 0) return Status::Error("cannot write a packet (disk full?): " + AvErrorText(ret));
    }
  }

  void Release() {
    sws_freeContext(scaler_);
    scaler_ = nullptr;
    av_frame_free(&frame_);
    av_packet_free(&packet_);
    avcodec_free_context(&context_);
    if (format_ != nullptr) {
      if (!(format_->oformat->flags & AVFMT_NOFILE) && format_->pb != nullptr) avio_closep(&format_->pb);
      avformat_free_context(format_);
      format_ = nullptr;
    }
  }

  std::string path_;
  std::string encoder_name_;
  int width_ = 0;
  int height_ = 0;
  int64_t next_pts_ = 0;
  bool header_written_ = false;
  bool closed_ = false;
  AVFormatContext* format_ = nullptr;
  AVStream* stream_ = nullptr;
  AVCodecContext* context_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  SwsContext* scaler_ = nullptr;
};

}  // namespace

bool VideoWriterOptions::Check() const {
  return fps > 0.0 && gop >= 1 && max_b_frames >= 0 && max_b_frames <= 16 && crf >= 0 && crf <= 51 && threads >= 0;
}

StatusOr<std::unique_ptr<VideoWriter>> VideoWriter::Open(const std::string& path, int width, int height,
                                                         const VideoWriterOptions& options) {
  if (!options.Check()) return Status::Error("invalid video writer options (fps > 0, gop >= 1, crf 0-51)");
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    return Status::Error("video size must be positive and even for yuv420p, got " + std::to_string(width) + "x" +
                         std::to_string(height));
  }
  internal::QuietFfmpegLogs();
  auto writer = std::make_unique<FfmpegVideoWriter>();
  Status status = writer->Init(path, width, height, options);
  if (!status.ok()) return status.WithContext(path);
  return std::unique_ptr<VideoWriter>(std::move(writer));
}

}  // namespace twinlabel
