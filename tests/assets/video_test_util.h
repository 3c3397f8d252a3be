#pragma once
// Helpers for the video tests: temp folders, running the ffmpeg CLI, and decoding a file independently of our
// decoder (ffmpeg rawvideo pipe) so frames can be compared.
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

namespace twinlabel::testing {

// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device device;
    path_ = std::filesystem::temp_directory_path() /
            ("twinlabel-" + tag + "-" + std::to_string(device()) + std::to_string(device()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  // Writes content (bytes as given) to a file of the folder; returns its path.
  std::string Write(const std::string& name, const std::string& content) const {
    std::ofstream(path_ / name, std::ios::binary) << content;
    return File(name);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command; returns its exit status.
inline int RunShell(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()); }

inline bool HaveFfmpeg() { return RunShell("ffmpeg -version") == 0; }

// Makes a test video with the ffmpeg CLI: "-f lavfi -i testsrc2=..." plus `args`, written to `path`.
inline bool MakeVideo(const std::string& lavfi_source, const std::string& args, const std::string& path) {
  const std::string command = "ffmpeg -nostdin -y -v error -f lavfi -i " + lavfi_source + " " + args + " \"" +
                              path + "\"";
  return RunShell(command) == 0;
}

// Decodes every frame of `path` with the ffmpeg CLI into BGR images (presentation order, no frame dropping or
// duplication). The swscale flags match our decoder's so the pixels can be compared exactly.
inline std::vector<cv::Mat> DecodeWithFfmpegCli(const std::string& path, int width, int height,
                                                int max_frames = -1) {
  std::vector<cv::Mat> frames;
  const std::string limit = max_frames > 0 ? " -frames:v " + std::to_string(max_frames) : std::string();
  // One decoder thread: FFmpeg's frame-threaded Theora/VP3 decode is not deterministic with 4+ threads (measured:
  // 1 to 4 of 6 runs of left.ogv differ at -threads 8 / 16, none at 1 or 2), and `-threads auto` follows the cores.
  const std::string command = "ffmpeg -nostdin -v error -threads 1 -i \"" + path + "\" -map 0:v:0" + limit +
                              " -fps_mode passthrough -sws_flags bicubic"
                              " -f rawvideo -pix_fmt bgr24 -";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return frames;
  const size_t bytes = size_t(width) * height * 3;
  while (true) {
    cv::Mat frame(height, width, CV_8UC3);
    if (std::fread(frame.data, 1, bytes, pipe) != bytes) break;
    frames.push_back(frame);
  }
  pclose(pipe);
  return frames;
}

// 64-bit FNV-1a of the pixels (rows only, so padding never matters).
inline uint64_t HashImage(const cv::Mat& image) {
  uint64_t hash = 1469598103934665603ull;
  for (int r = 0; r < image.rows; ++r) {
    const uint8_t* row = image.ptr<uint8_t>(r);
    const size_t n = size_t(image.cols) * image.elemSize();
    for (size_t i = 0; i < n; ++i) hash = (hash ^ row[i]) * 1099511628211ull;
  }
  return hash;
}

inline double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  double max_value = 0.0;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_value);
  return max_value;
}

}  // namespace twinlabel::testing
