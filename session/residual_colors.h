#pragma once
// The one colour ramp of residuals in the workstation (landmark pairs, stereo cloud points): green at 0, yellow at
// half the scale, red from the scale on; grey for a residual that is not a number (RGB, 0-1).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace twinlabel {

inline Eigen::Vector3f ResidualColor(double residual, double scale) {
  if (!std::isfinite(residual)) return {0.6f, 0.6f, 0.6f};
  const float t = static_cast<float>(std::clamp(residual / std::max(scale, 1e-9), 0.0, 1.0));
  // Green -> yellow over the first half, yellow -> red over the second: the middle stays bright.
  return t < 0.5f ? Eigen::Vector3f(2 * t, 0.85f, 0.15f) : Eigen::Vector3f(1.0f, 0.85f * (2 - 2 * t), 0.15f);
}

}  // namespace twinlabel
