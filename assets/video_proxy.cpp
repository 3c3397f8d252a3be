#include "assets/video_proxy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "assets/user_cache.h"
#include "assets/video_source.h"
#include "assets/video_writer.h"

namespace twinlabel {

std::string ScrubProxyPath(const std::string& video_path) {
  return UserCacheFile(video_path, "scrub-proxy", ".proxy.mp4");
}

bool ScrubProxyIsCurrent(const std::string& video_path, const std::string& proxy_path) {
  namespace fs = std::filesystem;
  std::error_code e1, e2;
  const auto video_time = fs::last_write_time(video_path, e1);
  const auto proxy_time = fs::last_write_time(proxy_path, e2);
  return !e1 && !e2 && proxy_time >= video_time && fs::file_size(proxy_path, e2) > 0 && !e2;
}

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
  // Written under a temporary name and renamed when complete, so a crash or a cancel never leaves a proxy that
  // looks finished.
  namespace fs = std::filesystem;
  std::error_code ignored;
  if (const fs::path folder = fs::path(proxy_path).parent_path(); !folder.empty()) fs::create_directories(folder, ignored);
  const std::string part_path = proxy_path + ".part.mp4";
  auto writer = VideoWriter::Open(part_path, result.width, result.height, writer_options);
  if (!writer.ok()) return writer.status();
  auto fail = [&](const Status& status) {
    (void)(*writer)->Close();  // already failing with `status`; the partial file is removed next
    fs::remove(part_path, ignored);
    return status;
  };
  cv::Mat small;
  for (int64_t i = 0; i < info.frame_count; ++i) {
    if ((options.cancel != nullptr && options.cancel->load()) || (options.job && options.job->IsCancelRequested())) {
      result.cancelled = true;
      break;
    }
    auto frame = (*source)->Frame(i);
    if (!frame.ok()) return fail(frame.status().WithContext("scrub proxy of " + video_path));
    cv::resize(*frame, small, cv::Size(result.width, result.height), 0, 0, cv::INTER_AREA);
    Status status = (*writer)->Write(small);
    if (!status.ok()) return fail(status.WithContext("scrub proxy " + part_path));
    ++result.frames_written;
    const double done = double(i + 1) / double(info.frame_count);
    if (options.progress != nullptr) options.progress->store(done);
    if (options.job != nullptr) options.job->SetProgress(done);
  }
  Status closed = (*writer)->Close();
  if (result.cancelled || !closed.ok()) {
    fs::remove(part_path, ignored);
    if (!closed.ok() && !result.cancelled) return closed;
  } else {
    std::error_code error;
    fs::rename(part_path, proxy_path, error);
    if (error) {
      fs::remove(part_path, ignored);
      return Status::Error("cannot move the scrub proxy to " + proxy_path + ": " + error.message());
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace twinlabel
