#include "tracking/static_overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twinlabel {

bool StaticOverlayOptions::Check() const {
  return scale > 0 && scale <= 1 && still_level > 0 && still_share > 0 && still_share <= 1 && min_frames >= 1 &&
         min_edge >= 0 && every >= 1 && grow_px >= 0;
}

StaticOverlay::StaticOverlay(int width, int height, const StaticOverlayOptions& options)
    : width_(width), height_(height), options_(options) {
  if (!options_.Check() || width <= 0 || height <= 0) throw std::invalid_argument("StaticOverlay: invalid options");
}

void StaticOverlay::Add(const cv::Mat& gray) {
  if (gray.type() != CV_8UC1 || gray.cols != width_ || gray.rows != height_)
    throw std::invalid_argument("StaticOverlay::Add: a grey image of the video's size is needed");
  if (fed_++ % options_.every != 0) return;
  const cv::Size small(std::max(8, static_cast<int>(std::lround(width_ * options_.scale))),
                       std::max(8, static_cast<int>(std::lround(height_ * options_.scale))));
  cv::Mat reduced;
  cv::resize(gray, reduced, small, 0, 0, cv::INTER_AREA);
  if (sum_.empty()) {
    sum_ = cv::Mat::zeros(small, CV_32F);
    still_ = cv::Mat::zeros(small, CV_32S);
  }
  cv::accumulate(reduced, sum_);
  ++frames_;
  if (!previous_.empty()) {
    cv::Mat diff;
    cv::absdiff(reduced, previous_, diff);
    ++compared_;
    cv::Mat still = diff < options_.still_level;  // 255 where still
    cv::Mat ones;
    still.convertTo(ones, CV_32S, 1.0 / 255.0);
    still_ += ones;
    if (compared_ >= options_.min_frames && ++since_update_ >= 10) Update();
  }
  previous_ = reduced;
}

void StaticOverlay::Update() {
  since_update_ = 0;
  cv::Mat mean;
  sum_.convertTo(mean, CV_32F, 1.0 / std::max(1, frames_));
  cv::Mat gx, gy, magnitude;
  cv::Sobel(mean, gx, CV_32F, 1, 0, 3, 0.25);
  cv::Sobel(mean, gy, CV_32F, 0, 1, 3, 0.25);
  cv::magnitude(gx, gy, magnitude);
  // Averaging over a moving scene blurs the tissue away; what stayed put keeps its edges.
  cv::Mat edges = magnitude >= options_.min_edge;
  cv::Mat still = still_ >= static_cast<int>(std::ceil(options_.still_share * compared_));
  cv::Mat small = edges & still;
  if (cv::countNonZero(small) == 0) {
    mask_.release();
    return;
  }
  cv::Mat full;
  cv::resize(small, full, cv::Size(width_, height_), 0, 0, cv::INTER_NEAREST);
  if (options_.grow_px > 0) {
    const int k = 2 * options_.grow_px + 1;
    cv::dilate(full, full, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
  }
  mask_ = full;
}

}  // namespace twinlabel
