// Video engine benchmark: sequential decode against the ffmpeg CLI on the same file, exact random seeks against
// the time to decode one GOP and against OpenCV's CAP_PROP_POS_FRAMES seeking (with its exactness), and the cost of
// stepping to a cached neighbour. Prints ratios measured in this run (the machine is shared and noisy).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/videoio.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "assets/video_proxy.h"
#include "assets/video_source.h"

namespace {

// A benchmark step that failed to decode would time nothing: stop with the message instead.
template <typename T>
void MustDecode(const T& frame) {
  if (!frame.ok()) {
    std::fprintf(stderr, "decode failed: %s\n", frame.status().message().c_str());
    std::exit(1);
  }
}

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

uint64_t Hash(const cv::Mat& image) {
  uint64_t hash = 1469598103934665603ull;
  for (int r = 0; r < image.rows; ++r) {
    const uint8_t* row = image.ptr<uint8_t>(r);
    for (size_t i = 0; i < size_t(image.cols) * image.elemSize(); ++i) hash = (hash ^ row[i]) * 1099511628211ull;
  }
  return hash;
}

double Percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return values[static_cast<size_t>(p * double(values.size() - 1) + 0.5)];
}

double TimeShell(const std::string& command) {
  const auto start = Clock::now();
  if (std::system((command + " >/dev/null 2>&1").c_str()) != 0) return -1.0;
  return Seconds(start);
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const int frames = argc > 1 ? std::atoi(argv[1]) : 240;
  const fs::path dir = fs::temp_directory_path() / "twinlabel-bench-video";
  fs::create_directories(dir);
  const std::string path = (dir / "bench_1280x1024_gop120.mp4").string();
  if (!fs::exists(path)) {
    const std::string make = "ffmpeg -nostdin -y -v error -f lavfi -i testsrc2=size=1280x1024:rate=30 -frames:v " +
                             std::to_string(frames) +
                             " -c:v libx264 -preset veryfast -g 120 -keyint_min 120 -sc_threshold 0 -bf 3 "
                             "-pix_fmt yuv420p " + path + ".part.mp4 && mv " + path + ".part.mp4 " + path;
    if (std::system(make.c_str()) != 0) {
      std::fprintf(stderr, "bench_video: ffmpeg CLI needed to make the test file\n");
      return 1;
    }
  }
  twinlabel::VideoOpenOptions uncached;
  uncached.cache_bytes = 1;
  uncached.use_index_cache = false;

  // 1. Sequential decode (ours, to BGR) vs the ffmpeg CLI (decode only, and decode + BGR conversion).
  auto start = Clock::now();
  auto source = twinlabel::VideoSource::Open(path, uncached);
  if (!source.ok()) {
    std::fprintf(stderr, "%s\n", source.status().message().c_str());
    return 1;
  }
  const double open_s = Seconds(start);
  const int64_t n = (*source)->info().frame_count;
  const int gop = (*source)->info().max_gop;
  // Timed: the decode loop alone (each frame checked for size, so it cannot be optimised away). The hashes that
  // the seek test compares against come from a second sequential pass, outside the timing.
  start = Clock::now();
  int64_t decoded = 0;
  for (int64_t i = 0; i < n; ++i) {
    auto frame = (*source)->Frame(i);
    if (frame.ok() && frame->cols == 1280) ++decoded;
  }
  const double ours_s = Seconds(start);
  if (decoded != n) {
    std::fprintf(stderr, "bench_video: only %lld of %lld frames decoded\n", static_cast<long long>(decoded),
                 static_cast<long long>(n));
    return 1;
  }
  std::vector<uint64_t> hashes(static_cast<size_t>(n));
  {
    auto reference = twinlabel::VideoSource::Open(path, uncached);
    for (int64_t i = 0; i < n; ++i) hashes[i] = Hash(*(*reference)->Frame(i));
  }
  const double cli_null_s = TimeShell("ffmpeg -nostdin -v error -i " + path + " -f null -");
  const double cli_bgr_s = TimeShell("ffmpeg -nostdin -v error -i " + path + " -pix_fmt bgr24 -f null -");
  const double per_frame = ours_s / double(n);
  std::printf("file: %s, %lld frames 1280x1024, GOP %d, index scan + open %.3f s\n", path.c_str(),
              static_cast<long long>(n), gop, open_s);
  // Throughput ratios (frames/s ours over frames/s ffmpeg; goal >= 0.95 against -f null). The CLI's time includes
  // its start and probe, so ours includes the open (index scan) too.
  const double ours_total_s = open_s + ours_s;
  std::printf("sequential decode: ours %.3f s + open %.3f s (%.1f fps, to BGR), ffmpeg -f null %.3f s, ffmpeg bgr24 "
              "-f null %.3f s; throughput ours/ffmpeg-null %.2f, ours/ffmpeg-bgr24 %.2f\n",
              ours_s, open_s, double(n) / ours_s, cli_null_s, cli_bgr_s, cli_null_s / ours_total_s,
              cli_bgr_s / ours_total_s);

  // 2. Random exact seeks (no cache) vs the time to decode one GOP sequentially.
  std::mt19937 rng(42);
  std::uniform_int_distribution<int64_t> pick(0, n - 1);
  std::vector<int64_t> targets(200);
  for (auto& t : targets) t = pick(rng);
  auto seeker = twinlabel::VideoSource::Open(path, uncached);
  std::vector<double> seek_ms;
  int exact = 0;
  for (int64_t t : targets) {
    start = Clock::now();
    auto frame = (*seeker)->Frame(t);
    seek_ms.push_back(1e3 * Seconds(start));
    if (frame.ok() && Hash(*frame) == hashes[t]) ++exact;
  }
  const double gop_ms = 1e3 * per_frame * gop;
  std::printf("random seek (200, uncached): p50 %.1f ms, p95 %.1f ms, exact %d/200; one GOP sequentially %.1f ms; "
              "ratio p50/GOP %.2f, p95/GOP %.2f\n",
              Percentile(seek_ms, 0.5), Percentile(seek_ms, 0.95), exact, gop_ms, Percentile(seek_ms, 0.5) / gop_ms,
              Percentile(seek_ms, 0.95) / gop_ms);

  // 3. OpenCV VideoCapture with CAP_PROP_POS_FRAMES: exactness against its own sequential decode.
  {
    cv::VideoCapture capture(path, cv::CAP_FFMPEG);
    if (!capture.isOpened()) {
      std::printf("opencv: cannot open the file with CAP_FFMPEG\n");
    } else {
      std::vector<uint64_t> cv_hashes;
      cv::Mat image;
      while (capture.read(image)) cv_hashes.push_back(Hash(image));
      std::vector<double> cv_ms;
      int cv_exact = 0;
      for (int64_t t : targets) {
        start = Clock::now();
        capture.set(cv::CAP_PROP_POS_FRAMES, double(t));
        const bool ok = capture.read(image);
        cv_ms.push_back(1e3 * Seconds(start));
        if (ok && t < int64_t(cv_hashes.size()) && Hash(image) == cv_hashes[t]) ++cv_exact;
      }
      std::printf("opencv CAP_PROP_POS_FRAMES (200): p50 %.1f ms, p95 %.1f ms, exact %d/200 (vs its own sequential "
                  "read of %zu frames); ours p50/opencv p50 %.2f\n",
                  Percentile(cv_ms, 0.5), Percentile(cv_ms, 0.95), cv_exact, cv_hashes.size(),
                  Percentile(seek_ms, 0.5) / Percentile(cv_ms, 0.5));
    }
  }

  // 4. Cached neighbour steps: jump into a GOP, then step back 30 and forward 30 frames.
  {
    twinlabel::VideoOpenOptions cached;
    cached.use_index_cache = false;
    auto stepper = twinlabel::VideoSource::Open(path, cached);
    const int64_t middle = std::min<int64_t>(n - 31, gop + gop / 2);
    MustDecode((*stepper)->Frame(middle));
    const int64_t decoded_before = (*stepper)->stats().frames_decoded;
    std::vector<double> back_ms, forward_cached_ms, forward_new_ms;
    for (int64_t i = middle - 1; i >= middle - 30; --i) {
      start = Clock::now();
      MustDecode((*stepper)->Frame(i));
      back_ms.push_back(1e3 * Seconds(start));
    }
    for (int64_t i = middle - 29; i <= middle + 30; ++i) {
      start = Clock::now();
      MustDecode((*stepper)->Frame(i));
      (i <= middle ? forward_cached_ms : forward_new_ms).push_back(1e3 * Seconds(start));
    }
    const int64_t decoded = (*stepper)->stats().frames_decoded - decoded_before;
    std::printf("neighbour steps (cache on): back p50 %.2f ms, forward over cached frames p50 %.2f ms, forward "
                "to new frames p50 %.2f ms; %lld decodes for 90 steps; ratio back step/one-frame-decode %.2f "
                "(goal: cached step <= 2 ms)\n",
                Percentile(back_ms, 0.5), Percentile(forward_cached_ms, 0.5), Percentile(forward_new_ms, 0.5),
                static_cast<long long>(decoded), Percentile(back_ms, 0.5) / (1e3 * per_frame));
  }

  // 4b. The workstation's setting: prefetch on. Stepping forward at a key-repeat pace (40 ms apart) through frames
  // never requested before.
  {
    twinlabel::VideoOpenOptions prefetching;
    prefetching.use_index_cache = false;
    prefetching.prefetch = true;
    auto stepper = twinlabel::VideoSource::Open(path, prefetching);
    const int64_t first = std::min<int64_t>(n - 31, gop / 2);
    MustDecode((*stepper)->Frame(first));
    std::vector<double> step_ms;
    for (int64_t i = first + 1; i <= first + 30; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(40));
      start = Clock::now();
      MustDecode((*stepper)->Frame(i));
      step_ms.push_back(1e3 * Seconds(start));
    }
    std::printf("forward steps with prefetch (40 ms apart, new frames): p50 %.2f ms, p95 %.2f ms\n",
                Percentile(step_ms, 0.5), Percentile(step_ms, 0.95));
  }

  // 5. Scrub proxy: build it, then 200 random exact accesses without a cache (goal <= 16 ms each).
  {
    const std::string proxy_path = (dir / "bench_1280x1024_gop120.proxy.mp4").string();
    start = Clock::now();
    auto built = twinlabel::BuildScrubProxy(path, proxy_path);
    const double build_s = Seconds(start);
    if (!built.ok()) {
      std::fprintf(stderr, "%s\n", built.status().message().c_str());
      return 1;
    }
    auto proxy = twinlabel::VideoSource::Open(proxy_path, uncached);
    std::vector<double> proxy_ms;
    for (int64_t t : targets) {
      start = Clock::now();
      auto frame = (*proxy)->Frame(t);
      proxy_ms.push_back(1e3 * Seconds(start));
      if (!frame.ok()) {
        std::fprintf(stderr, "proxy frame %lld: %s\n", static_cast<long long>(t), frame.status().message().c_str());
        return 1;
      }
    }
    std::printf("scrub proxy %dx%d built in %.2f s (%.0f fps); random access (200, uncached): p50 %.2f ms, p95 %.2f ms; "
                "ratio proxy p50 / full-resolution seek p50 %.3f\n",
                built->width, built->height, build_s, double(built->frames_written) / build_s,
                Percentile(proxy_ms, 0.5), Percentile(proxy_ms, 0.95),
                Percentile(proxy_ms, 0.5) / Percentile(seek_ms, 0.5));
  }
  return 0;
}
