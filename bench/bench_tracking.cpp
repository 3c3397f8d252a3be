// Propagation throughput including decode on a 1280x1024 H.264 synthetic video with 2 worker threads (one
// decoder each), against decode alone with the same threads, measured in the same run. Goal: >= 120 frames/s.
// Both decode to grey, as `twinlabel track` does. CPU time per frame is printed too: it moves less than wall time
// when other work shares the machine.
// Usage: bench_tracking [--frames N] [--threads T] [--interval K] [--video PATH (kept between runs)]
//                       [--klt-window PX] [--klt-levels L] [--klt-iterations N] [--klt-epsilon PX] [--klt-fast-levels L]
//                       [--max-features N] [--fb-check 0|1] [--max-tracking-width PX] [--refresh-every N]
//                       [--loop-closure-every N (0: off)] [--reacquire 0|1]
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <ctime>

#include "assets/video_source.h"
#include "assets/video_writer.h"
#include "tests/tracking/tracking_scene.h"
#include "tracking/pose_propagation.h"

namespace tl = twinlabel;
using Clock = std::chrono::steady_clock;

namespace {

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the whole process (all threads): less disturbed than wall time by other work on a shared box.
double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

tl::testing::TrackingSceneOptions SceneOptions(int frames) {
  tl::testing::TrackingSceneOptions o;
  o.width = 1280;
  o.height = 1024;
  o.focal_px = 1200.0;
  o.frames = frames;
  o.seed = 17;
  return o;
}

// Runs `work(thread, task)` over tasks 0..n-1 on `threads` threads (tasks taken in order).
void RunParallel(int threads, int n, const std::function<void(int, int)>& work) {
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int i = next++; i < n; i = next++) work(t, i);
    });
  }
  for (auto& th : pool) th.join();
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 361, threads = 2, interval = 90;
  tl::PropagationOptions options;
  std::string video = (std::filesystem::temp_directory_path() / "twinlabel_bench_tracking_1280x1024.mp4").string();
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--interval")) interval = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--video")) video = argv[i + 1];
    else if (!std::strcmp(argv[i], "--klt-window")) options.tracker.klt_window_px = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--klt-levels")) options.tracker.klt_levels = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--klt-iterations")) options.tracker.klt_iterations = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--klt-epsilon")) options.tracker.klt_epsilon_px = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--klt-fast-levels")) options.tracker.klt_fast_levels = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--max-features")) options.tracker.max_features = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--fb-check")) options.tracker.forward_backward_check = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--max-tracking-width")) options.max_tracking_width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--refresh-every")) options.tracker.refresh_every = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--loop-closure-every")) options.loop_closure_every = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--reacquire")) options.reacquire = std::atoi(argv[i + 1]) != 0;
    else return std::fprintf(stderr, "unknown option %s\n", argv[i]), 2;
  }
  const tl::testing::TrackingSceneOptions so = SceneOptions(frames);
  // Ground truth and camera are cheap; rendering the frames is not, so the video is kept between runs.
  tl::testing::TrackingSceneOptions header = so;
  header.frames = 1;
  tl::testing::TrackingScene scene = tl::testing::MakeTrackingScene(header);
  scene.gt.clear();
  for (int i = 0; i < frames; ++i) scene.gt.push_back(tl::testing::SceneTrajectory(i, so.speed));
  {
    auto probe = tl::VideoSource::Open(video);
    if (!probe.ok() || (*probe)->info().frame_count != frames || (*probe)->info().width != so.width) {
      std::fprintf(stderr, "rendering %d frames at %dx%d into %s ...\n", frames, so.width, so.height, video.c_str());
      const auto t0 = Clock::now();
      tl::VideoWriterOptions vo;
      vo.fps = 60.0;
      vo.gop = 60;
      vo.crf = 16;
      auto writer = tl::VideoWriter::Open(video, so.width, so.height, vo);
      if (!writer.ok()) return std::fprintf(stderr, "%s\n", writer.status().message().c_str()), 1;
      for (int start = 0; start < frames; start += 30) {
        tl::testing::TrackingSceneOptions chunk = so;
        chunk.frames = std::min(frames, start + 30);
        chunk.first_frame = start;  // rendered chunk-wise to bound memory
        tl::testing::TrackingScene part = tl::testing::MakeTrackingScene(chunk);
        for (int i = start; i < chunk.frames; ++i) {
          cv::Mat bgr;
          cv::cvtColor(part.frames[static_cast<size_t>(i - start)], bgr, cv::COLOR_GRAY2BGR);
          if (!(*writer)->Write(bgr).ok()) return 1;
        }
      }
      if (!(*writer)->Close().ok()) return 1;
      std::fprintf(stderr, "rendered in %.1f s\n", Seconds(t0));
    }
  }
  std::vector<std::pair<int, int>> intervals;
  for (int k = 0; k + interval < frames; k += interval) intervals.push_back({k, k + interval});
  tl::VideoOpenOptions open_options;
  open_options.cache_bytes = size_t(64) << 20;
  open_options.grey = true;  // as `twinlabel track` decodes (the reference decodes the same way)

  // Reference: decode the same frame ranges with the same threads, one decoder per thread.
  std::vector<std::unique_ptr<tl::VideoSource>> decoders(static_cast<size_t>(threads));
  for (auto& d : decoders) d = tl::VideoSource::Open(video, open_options).value();
  auto t0 = Clock::now();
  double cpu0 = CpuSeconds();
  std::atomic<int64_t> decoded{0};
  RunParallel(threads, static_cast<int>(intervals.size()), [&](int t, int i) {
    for (int f = intervals[static_cast<size_t>(i)].first; f <= intervals[static_cast<size_t>(i)].second; ++f) {
      if (decoders[static_cast<size_t>(t)]->Frame(f).ok()) ++decoded;
    }
  });
  const double decode_s = Seconds(t0);
  const double decode_cpu_s = CpuSeconds() - cpu0;

  // Propagation including decode: each interval forward and backward and fused, as `twinlabel track` does.
  for (auto& d : decoders) d = tl::VideoSource::Open(video, open_options).value();
  std::mutex mutex;
  double error_sum = 0, rot_max = 0;
  int64_t posed = 0, covered = 0;
  t0 = Clock::now();
  cpu0 = CpuSeconds();
  RunParallel(threads, static_cast<int>(intervals.size()), [&](int t, int i) {
    const auto [k0, k1] = intervals[static_cast<size_t>(i)];
    auto* video_source = decoders[static_cast<size_t>(t)].get();
    const tl::FrameSource source = [video_source](int64_t f) { return video_source->Frame(f); };
    tl::IntervalTrackingResult r = tl::TrackInterval(source, k0, scene.gt[static_cast<size_t>(k0)], k1,
                                                     scene.gt[static_cast<size_t>(k1)], scene.camera, scene.twin,
                                                     options);
    std::lock_guard<std::mutex> lock(mutex);
    covered += k1 - k0;
    for (const tl::PropagatedPose& p : r.fusion.poses) {
      error_sum += tl::testing::VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0];
      rot_max = std::max(rot_max, tl::RotationDistance(p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)]));
      ++posed;
    }
  });
  const double track_s = Seconds(t0);
  const double track_cpu_s = CpuSeconds() - cpu0;
  const double decode_fps = static_cast<double>(decoded) / decode_s;
  const double track_fps = static_cast<double>(covered) / track_s;
  std::printf("video %dx%d, %d frames, %zu intervals of %d, %d threads\n", so.width, so.height, frames,
              intervals.size(), interval, threads);
  std::printf("decode alone:            %8.1f frames/s (%.2f s)\n", decode_fps, decode_s);
  std::printf("propagation incl decode: %8.1f frames/s (%.2f s), goal >= 120\n", track_fps, track_s);
  std::printf("ratio propagation/decode: %.3f\n", track_fps / decode_fps);
  std::printf("CPU per frame: decode %.2f ms, propagation incl decode %.2f ms (ratio %.3f)\n",
              1e3 * decode_cpu_s / static_cast<double>(decoded), 1e3 * track_cpu_s / static_cast<double>(covered),
              (decode_cpu_s / static_cast<double>(decoded)) / (track_cpu_s / static_cast<double>(covered)));
  std::printf("accuracy: %lld posed frames, mean vertex error %.3f mm, max rotation error %.3f deg\n",
              static_cast<long long>(posed), posed ? error_sum / static_cast<double>(posed) : 0.0,
              rot_max * 180.0 / M_PI);
  return 0;
}
