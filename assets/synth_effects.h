#pragma once
// The image-space degradations of synthetic scenes, applied to a rendered (display-space, 8-bit BGR) frame in
// this order: sliding speculars on the organ, smoke, motion blur, exposure gain, black / blank replacement,
// console overlay. Each is a pure function of the schedule, the frame index and the view, so frames may be
// degraded on any thread. Duplicated frames are the writer's business (they repeat the previous output).
#include <opencv2/core.hpp>

#include "assets/synth_degrade.h"

namespace twinlabel {

// Degrades frame `index` of `bgr` (CV_8UC3) in place. twin_mask (CV_8UC1, same size, non-zero = the twin is the
// nearest surface) confines the speculars to the organ; view 0 = left, 1 = right (its own sensor noise).
void ApplyDegradations(const SynthConditionSchedule& schedule, int index, const cv::Mat& twin_mask, cv::Mat& bgr,
                       int view = 0);

// The smoke opacity (CV_32FC1, 0-1) of frame `index` at `density` for an image of `size`: smooth, drifting,
// patchy at partial density and nearly uniform when dense.
cv::Mat SmokeOpacity(uint32_t seed, int index, double fps, double density, cv::Size size);

// A normalised linear motion-blur kernel (CV_32FC1) of `length_px` along `angle_rad`.
cv::Mat MotionBlurKernel(double length_px, double angle_rad);

}  // namespace twinlabel
