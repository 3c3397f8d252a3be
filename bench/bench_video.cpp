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
  // bench_video [FRAMES] [seek]: "seek" stops after the random-seek comparison.
  const int frames = argc > 1 ? std::atoi(argv[1]) : 240;
  const bool seek_only = argc > 2 && std::string(argv[2]) == "seek";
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

  // 2 + 3. Random exact seeks without a cache: ours (skipping the non-reference frames before a jump's target),
  // ours decoding every frame (the earlier behaviour), and OpenCV's CAP_PROP_POS_FRAMES, interleaved target by
  // target, with a one-GOP sequential decode (fresh source, frames 0..GOP-1 to BGR) timed every 10 targets, so
  // that all of them see the same load on this shared machine. OpenCV's exactness is against its own sequential
  // read.
  std::mt19937 rng(42);
  std::uniform_int_distribution<int64_t> pick(0, n - 1);
  std::vector<int64_t> targets(200);
  for (auto& t : targets) t = pick(rng);
  twinlabel::VideoOpenOptions no_skip = uncached;
  no_skip.skip_nonref_on_jump = false;
  auto seeker = twinlabel::VideoSource::Open(path, uncached);
  auto plain_seeker = twinlabel::VideoSource::Open(path, no_skip);
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  std::vector<uint64_t> cv_hashes;
  if (capture.isOpened()) {
    cv::Mat image;
    while (capture.read(image)) cv_hashes.push_back(Hash(image));
  }
  std::vector<double> seek_ms, plain_ms, cv_ms, gop_samples_ms, decodes_per_seek, plain_decodes_per_seek;
  int exact = 0, plain_exact = 0, cv_exact = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    const int64_t t = targets[k];
    if (k % 10 == 0) {
      auto fresh = twinlabel::VideoSource::Open(path, uncached);
      start = Clock::now();
      for (int64_t i = 0; i < gop && i < n; ++i) MustDecode((*fresh)->Frame(i));
      gop_samples_ms.push_back(1e3 * Seconds(start));
    }
    int64_t before = (*seeker)->stats().frames_decoded;
    start = Clock::now();
    auto frame = (*seeker)->Frame(t);
    seek_ms.push_back(1e3 * Seconds(start));
    decodes_per_seek.push_back(double((*seeker)->stats().frames_decoded - before));
    if (frame.ok() && Hash(*frame) == hashes[t]) ++exact;

    before = (*plain_seeker)->stats().frames_decoded;
    start = Clock::now();
    auto plain = (*plain_seeker)->Frame(t);
    plain_ms.push_back(1e3 * Seconds(start));
    plain_decodes_per_seek.push_back(double((*plain_seeker)->stats().frames_decoded - before));
    if (plain.ok() && Hash(*plain) == hashes[t]) ++plain_exact;

    if (capture.isOpened()) {
      cv::Mat image;
      start = Clock::now();
      capture.set(cv::CAP_PROP_POS_FRAMES, double(t));
      const bool ok = capture.read(image);
      cv_ms.push_back(1e3 * Seconds(start));
      if (ok && t < int64_t(cv_hashes.size()) && Hash(image) == cv_hashes[t]) ++cv_exact;
    }
  }
  const double gop_ms = Percentile(gop_samples_ms, 0.5);
  std::printf("one GOP sequentially (%d frames to BGR, median of %zu interleaved runs): %.1f ms\n", gop,
              gop_samples_ms.size(), gop_ms);
  std::printf("random seek (200, uncached, skip non-reference before the target): p50 %.1f ms, p95 %.1f ms, exact "
              "%d/200, frames output per seek p50 %.0f p95 %.0f; ratio p50/GOP %.2f, p95/GOP %.2f\n",
              Percentile(seek_ms, 0.5), Percentile(seek_ms, 0.95), exact, Percentile(decodes_per_seek, 0.5),
              Percentile(decodes_per_seek, 0.95), Percentile(seek_ms, 0.5) / gop_ms,
              Percentile(seek_ms, 0.95) / gop_ms);
  std::printf("random seek (200, uncached, every frame decoded): p50 %.1f ms, p95 %.1f ms, exact %d/200, frames "
              "output per seek p50 %.0f p95 %.0f; ratio p50/GOP %.2f, p95/GOP %.2f\n",
              Percentile(plain_ms, 0.5), Percentile(plain_ms, 0.95), plain_exact,
              Percentile(plain_decodes_per_seek, 0.5), Percentile(plain_decodes_per_seek, 0.95),
              Percentile(plain_ms, 0.5) / gop_ms, Percentile(plain_ms, 0.95) / gop_ms);
  if (cv_ms.empty()) {
    std::printf("opencv: cannot open the file with CAP_FFMPEG\n");
  } else {
    std::printf("opencv CAP_PROP_POS_FRAMES (200): p50 %.1f ms, p95 %.1f ms, exact %d/200 (vs its own sequential "
                "read of %zu frames); ours p50/opencv p50 %.2f (every frame decoded: %.2f), ours p95/opencv p95 "
                "%.2f\n",
                Percentile(cv_ms, 0.5), Percentile(cv_ms, 0.95), cv_exact, cv_hashes.size(),
                Percentile(seek_ms, 0.5) / Percentile(cv_ms, 0.5), Percentile(plain_ms, 0.5) / Percentile(cv_ms, 0.5),
                Percentile(seek_ms, 0.95) / Percentile(cv_ms, 0.95));
  }

  if (seek_only) return 0;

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
