#include "assets/image_sequence.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/frame_cache.h"

namespace twinlabel {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool IsImageExtension(const std::string& extension) {
  const std::string e = Lower(extension);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

// Image to 8-bit BGR: drops alpha, expands grey, scales 16-bit down.
cv::Mat ToBgr8(const cv::Mat& image) {
  cv::Mat eight = image;
  if (image.depth() == CV_16U) image.convertTo(eight, CV_8U, 1.0 / 257.0);
  cv::Mat bgr;
  if (eight.channels() == 1) {
    cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
  } else if (eight.channels() == 4) {
    cv::cvtColor(eight, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = eight;
  }
  return bgr;
}

class ImageSequenceSource final : public VideoSource {
 public:
  ImageSequenceSource(std::vector<std::string> files, const VideoOpenOptions& options)
      : files_(std::move(files)), grey_(options.grey), cache_(options.cache_bytes) {
    info_.fps = options.image_sequence_fps;
    info_.frame_count = static_cast<int64_t>(files_.size());
    info_.codec = "image";
    info_.container = "image-sequence";
    info_.is_image_sequence = true;
    info_.num_keyframes = static_cast<int>(files_.size());
    info_.max_gop = 1;
    info_.frame_times_s.resize(files_.size());
    for (size_t i = 0; i < files_.size(); ++i) info_.frame_times_s[i] = double(i) / info_.fps;
  }

  Status Init() {
    const cv::Mat first = cv::imread(files_.front(), cv::IMREAD_UNCHANGED);
    if (first.empty()) return Status::Error("cannot read the first image " + files_.front());
    info_.width = first.cols;
    info_.height = first.rows;
    const std::string e = Lower(std::filesystem::path(files_.front()).extension().string());
    info_.codec = e == ".jpg" || e == ".jpeg" ? "mjpeg" : e.substr(1);
    return Status::Ok();
  }

  const VideoInfo& info() const override { return info_; }

  StatusOr<cv::Mat> Frame(int64_t index) override {
    if (index < 0 || index >= info_.frame_count) {
      return Status::Error("frame " + std::to_string(index) + " is out of range: the sequence has " +
                           std::to_string(info_.frame_count) + " images");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto hit = cache_.Get(index)) return hit->clone();
    const std::string& file = files_[static_cast<size_t>(index)];
    const cv::Mat raw = cv::imread(file, cv::IMREAD_UNCHANGED);
    if (raw.empty()) return Status::Error("cannot read image " + file + " (frame " + std::to_string(index) + ")");
    cv::Mat bgr = ToBgr8(raw);
    if (grey_) {
      cv::Mat grey;
      cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
      bgr = grey;
    }
    if (bgr.cols != info_.width || bgr.rows != info_.height) {
      return Status::Error("image " + file + " is " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                           ", the sequence is " + std::to_string(info_.width) + "x" + std::to_string(info_.height));
    }
    if (!bgr.isContinuous() || bgr.data == raw.data) bgr = bgr.clone();
    cache_.Put(index, bgr, ImageBytes(bgr));
    return bgr.clone();
  }

 private:
  std::vector<std::string> files_;
  bool grey_ = false;  // Frame() returns grey (VideoOpenOptions::grey)
  VideoInfo info_;
  std::mutex mutex_;
  FrameCache cache_;
};

}  // namespace

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      size_t ei = i, ej = j;
      while (ei < a.size() && std::isdigit(static_cast<unsigned char>(a[ei]))) ++ei;
      while (ej < b.size() && std::isdigit(static_cast<unsigned char>(b[ej]))) ++ej;
      // Compare by value: strip leading zeros, then by length, then digit by digit.
      size_t zi = i, zj = j;
      while (zi + 1 < ei && a[zi] == '0') ++zi;
      while (zj + 1 < ej && b[zj] == '0') ++zj;
      if (ei - zi != ej - zj) return ei - zi < ej - zj;
      const int cmp = a.compare(zi, ei - zi, b, zj, ej - zj);
      if (cmp != 0) return cmp < 0;
      if (ei - i != ej - j) return ei - i < ej - j;  // "2" before "02" so the order is total
      i = ei;
      j = ej;
      continue;
    }
    const char ca = static_cast<char>(std::tolower(static_cast<unsigned char>(a[i])));
    const char cb = static_cast<char>(std::tolower(static_cast<unsigned char>(b[j])));
    if (ca != cb) return ca < cb;
    ++i;
    ++j;
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;
}

StatusOr<std::vector<std::string>> ListImageSequence(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (!fs::is_directory(folder, error)) return Status::Error("not a folder: " + folder);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    if (!entry.is_regular_file()) continue;
    if (IsImageExtension(entry.path().extension().string())) names.push_back(entry.path().filename().string());
  }
  if (error) return Status::Error("cannot list " + folder + ": " + error.message());
  if (names.empty()) return Status::Error("no PNG/JPG/BMP/TIFF images in " + folder);
  std::sort(names.begin(), names.end(), NaturalLess);
  std::vector<std::string> files;
  files.reserve(names.size());
  for (const auto& name : names) files.push_back((fs::path(folder) / name).string());
  return files;
}

StatusOr<std::unique_ptr<VideoSource>> OpenImageSequence(const std::string& folder,
                                                         const VideoOpenOptions& options) {
  if (!options.Check()) return Status::Error("invalid video open options");
  auto files = ListImageSequence(folder);
  if (!files.ok()) return files.status();
  auto source = std::make_unique<ImageSequenceSource>(std::move(files).value(), options);
  Status status = source->Init();
  if (!status.ok()) return status.WithContext(folder);
  return std::unique_ptr<VideoSource>(std::move(source));
}

}  // namespace twinlabel
