#pragma once
// What a frame shows, measured without any pose: brightness, contrast, sharpness and how much of it is black or
// saturated, on a small copy of the image. The tracker uses it to give no pose to frames where nothing can be seen
// (scope out of the body: black or blank), the anomaly check to flag exposure, blur, smoke and repeated frames.
#include <opencv2/core.hpp>

namespace twinlabel {

// Figures of one frame (8-bit levels on the grey image reduced to at most FrameContentOptions::work_width).
struct FrameContent {
  double mean = 0.0;             // mean grey level 0..255
  double stddev = 0.0;           // standard deviation of the grey levels
  double dark_fraction = 0.0;    // share of pixels at or below `dark_level`
  double bright_fraction = 0.0;  // share of pixels at or above `bright_level`
  double contrast = 0.0;         // 95th minus 5th percentile of the grey levels
  double spread = 0.0;           // 90th minus 10th percentile (blind to a burned-in overlay of a few % of the image)
  double sharpness = 0.0;        // mean absolute Laplacian of the reduced image (falls with blur and haze)
};

struct FrameContentOptions {
  // Width (px) of the reduced copy the figures are measured on; smaller is faster.
  int work_width = 160;
  int dark_level = 16;
  int bright_level = 245;
  // Nothing to see: almost every pixel dark (scope out, black frame; a burned-in console may cover the rest) ...
  double black_dark_fraction = 0.9;
  // ... or a near-uniform image at any level (lens against tissue or gauze, white balance card, blank feed): the
  // 10-90 % percentile spread at most this.
  double blank_contrast = 12.0;
  bool Check() const;
};

// Measures a grey or BGR(A) 8-bit image of any size.
FrameContent MeasureFrameContent(const cv::Mat& image, const FrameContentOptions& options = {});

// The reduced grey copy (at most options.work_width wide, 8-bit) the figures are measured on. MeasureFrameContent
// and FrameDifference take it as it is (it is already small), so a scan over a video reduces each frame once.
cv::Mat ReduceForFrameContent(const cv::Mat& image, const FrameContentOptions& options = {});

enum class FrameContentClass { kContent, kBlack, kBlank };
// "content", "black", "blank".
const char* FrameContentClassName(FrameContentClass c);

// Black: almost all of it dark; blank: near-uniform (see the options). Such frames get no pose.
FrameContentClass ClassifyFrameContent(const FrameContent& content, const FrameContentOptions& options = {});

// Mean absolute grey difference (8-bit levels) between two images of one size on reduced copies: ~0 for a frame the
// recorder repeated, large for a scene cut.
double FrameDifference(const cv::Mat& a, const cv::Mat& b, const FrameContentOptions& options = {});

}  // namespace twinlabel
