#include "tracking/frame_content.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twinlabel {
namespace {

cv::Mat ReducedGrey(const cv::Mat& image, int work_width) {
  if (image.empty() || image.depth() != CV_8U) throw std::invalid_argument("frame content: an 8-bit image is needed");
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else {
    cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  }
  if (grey.cols <= work_width) return grey;
  const int h = std::max(1, static_cast<int>(std::lround(static_cast<double>(grey.rows) * work_width / grey.cols)));
  cv::Mat reduced;
  cv::resize(grey, reduced, cv::Size(work_width, h), 0, 0, cv::INTER_AREA);
  return reduced;
}

}  // namespace

cv::Mat ReduceForFrameContent(const cv::Mat& image, const FrameContentOptions& options) {
  if (!options.Check()) throw std::invalid_argument("ReduceForFrameContent: invalid FrameContentOptions");
  return ReducedGrey(image, options.work_width);
}

bool FrameContentOptions::Check() const {
  return work_width >= 8 && dark_level >= 0 && dark_level < bright_level && bright_level <= 255 &&
         black_dark_fraction > 0 && black_dark_fraction <= 1 && blank_contrast >= 0;
}

FrameContent MeasureFrameContent(const cv::Mat& image, const FrameContentOptions& options) {
  if (!options.Check()) throw std::invalid_argument("MeasureFrameContent: invalid FrameContentOptions");
  const cv::Mat grey = ReducedGrey(image, options.work_width);
  FrameContent c;
  int histogram[256] = {0};
  for (int y = 0; y < grey.rows; ++y) {
    const uint8_t* row = grey.ptr<uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) ++histogram[row[x]];
  }
  const double n = static_cast<double>(grey.total());
  double sum = 0, sum2 = 0, dark = 0, bright = 0;
  for (int v = 0; v < 256; ++v) {
    sum += static_cast<double>(v) * histogram[v];
    sum2 += static_cast<double>(v) * v * histogram[v];
    if (v <= options.dark_level) dark += histogram[v];
    if (v >= options.bright_level) bright += histogram[v];
  }
  c.mean = sum / n;
  c.stddev = std::sqrt(std::max(0.0, sum2 / n - c.mean * c.mean));
  c.dark_fraction = dark / n;
  c.bright_fraction = bright / n;
  auto percentile = [&](double q) {
    const double target = q * n;
    double seen = 0;
    for (int v = 0; v < 256; ++v) {
      seen += histogram[v];
      if (seen >= target) return static_cast<double>(v);
    }
    return 255.0;
  };
  c.contrast = percentile(0.95) - percentile(0.05);
  c.spread = percentile(0.90) - percentile(0.10);
  if (grey.rows >= 3 && grey.cols >= 3) {
    cv::Mat laplacian;
    cv::Laplacian(grey, laplacian, CV_16S, 1);
    c.sharpness = cv::mean(cv::abs(laplacian))[0];
  }
  return c;
}

const char* FrameContentClassName(FrameContentClass c) {
  switch (c) {
    case FrameContentClass::kContent: return "content";
    case FrameContentClass::kBlack: return "black";
    case FrameContentClass::kBlank: return "blank";
  }
  return "content";
}

FrameContentClass ClassifyFrameContent(const FrameContent& content, const FrameContentOptions& options) {
  if (content.dark_fraction >= options.black_dark_fraction) return FrameContentClass::kBlack;
  if (content.spread <= options.blank_contrast) return FrameContentClass::kBlank;
  return FrameContentClass::kContent;
}

double FrameDifference(const cv::Mat& a, const cv::Mat& b, const FrameContentOptions& options) {
  if (a.size() != b.size()) throw std::invalid_argument("FrameDifference: images of different sizes");
  const cv::Mat ra = ReducedGrey(a, options.work_width);
  const cv::Mat rb = ReducedGrey(b, options.work_width);
  cv::Mat diff;
  cv::absdiff(ra, rb, diff);
  return cv::mean(diff)[0];
}

}  // namespace twinlabel
