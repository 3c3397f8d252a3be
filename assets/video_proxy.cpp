#include "assets/video_proxy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "assets/video_source.h"
#include "assets/video_writer.h"

namespace twinlabel {

std::string ScrubProxyPath(const std::string& video_path) { return video_path + ".proxy.mp4"; }

StatusOr<ScrubProxyResult> BuildScrubProxy(const std::string& video_path, const std::string& proxy_path,
                                           const ScrubProxyOptions& options) {
  if (!options.Check()) return Status::Error("invalid scrub proxy options (max_side >= 16, crf 0-51)");
  const auto start = std::chrono::steady_clock::now();
  VideoOpenOptions open_options;
  open_options.cache_bytes = 0;  // sequential pass: nothing is read twice
  auto source = VideoSource::Open(video_path, open_options);
  if (!source.ok()) return source.status();
  const VideoInfo& info = (*source)->info();
  const double scale = std::min(1.0, double(options.max_side) / double(std::max(info.width, info.height)));
  ScrubProxyResult result;
  result.width = std::max(2, 2 * static_cast<int>(std::lround(info.width * scale / 2.0)));
  result.height = std::max(2, 2 * static_cast<int>(std::lround(info.height * scale / 2.0)));
  VideoWriterOptions writer_options;
  writer_options.fps = info.fps > 0.0 ? info.fps : 25.0;
  writer_options.gop = 1;
  writer_options.max_b_frames = 0;
  writer_options.crf = options.crf;
  writer_options.preset = "ultrafast";
  auto writer = VideoWriter::Open(proxy_path, result.width, result.height, writer_options);
  if (!writer.ok()) return writer.status();
  cv::Mat small;
  for (int64_t i = 0; i < info.frame_count; ++i) {
    if (options.cancel != nullptr && options.cancel->load()) {
      result.cancelled = true;
      break;
    }
    auto frame = (*source)->Frame(i);
    if (!frame.ok()) {
      (*writer)->Close();
      std::error_code ignored;
      std::filesystem::remove(proxy_path, ignored);
      return frame.status().WithContext("scrub proxy of " + video_path);
    }
    cv::resize(*frame, small, cv::Size(result.width, result.height), 0, 0, cv::INTER_AREA);
    Status status = (*writer)->Write(small);
    if (!status.ok()) return status;
    ++result.frames_written;
    if (options.progress != nullptr) options.progress->store(double(i + 1) / double(info.frame_count));
  }
  Status closed = (*writer)->Close();
  if (result.cancelled) {
    std::error_code ignored;
    std::filesystem::remove(proxy_path, ignored);
  } else if (!closed.ok()) {
    return closed;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace twinlabel
