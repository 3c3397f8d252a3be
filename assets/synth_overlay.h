#pragma once
// The burned-in console overlay of degraded synthetic scenes: opaque boxes with crisp text and a small icon at
// fixed image positions (corners), and a clock that changes once per second of video time. The pixels of the
// static boxes are identical in every frame; none of it moves with the tissue.
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace twinlabel {

// One overlay box in image pixels; `is_static` = its pixels never change (the clock's do, once a second).
struct SynthOverlayBox {
  std::string name;  // "title", "clock", "icon", "status"
  cv::Rect rect;
  bool is_static = true;
};

// The overlay's boxes for an image of width x height (scaled with the height, always inside the image).
std::vector<SynthOverlayBox> SynthOverlayLayout(int width, int height);

// Draws the overlay of frame `index` (clock = a seed-dependent start time + index / fps, whole seconds) on a
// CV_8UC3 image.
void DrawSynthOverlay(int index, double fps, uint32_t seed, cv::Mat& bgr);

}  // namespace twinlabel
