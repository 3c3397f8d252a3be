#include "tracking/pose_network_range.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace twinlabel {
namespace {

const char* const kValueNames[12] = {"r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22",
                                     "t_x", "t_y", "t_z"};

std::string Line(const char* format, const char* name, double v, double lo, double hi) {
  char buf[160];
  std::snprintf(buf, sizeof buf, format, name, v, lo, hi);
  return buf;
}

}  // namespace

bool TrainingRangeOptions::Check() const {
  return margin >= 0 && min_slack_mm >= 0 && min_slack_deg >= 0 && image_sigma > 0 && max_orthonormality > 0;
}

TrainingRangeCheck CheckTrainingRange(const PoseNetworkCard& card, const PoseNetworkPrediction& p,
                                      const TrainingRangeOptions& options) {
  TrainingRangeCheck check;
  if (p.orthonormality_error > options.max_orthonormality) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "rotation output %.3f from orthonormal (limit %.3f)", p.orthonormality_error,
                  options.max_orthonormality);
    check.reasons.push_back(buf);
  }
  if (card.distribution) {
    const PoseTrainingDistribution& d = *card.distribution;
    check.distribution_known = true;
    const auto r = p.network_pose.RotationRowMajor();
    const Eigen::Vector3d& t = p.network_pose.translation;
    if (d.mean_rotation) {
      const double angle = RotationDistance(p.network_pose, Rigid3(*d.mean_rotation, Eigen::Vector3d::Zero()));
      const double limit =
          d.max_angle_from_mean + std::max(options.margin * d.max_angle_from_mean, options.min_slack_deg * M_PI / 180);
      if (angle > limit) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "rotation %.1f deg from the training mean (trained up to %.1f)",
                      angle * 180 / M_PI, d.max_angle_from_mean * 180 / M_PI);
        check.reasons.push_back(buf);
      }
    }
    for (size_t i = d.mean_rotation ? 9 : 0; i < 12; ++i) {
      const double v = i < 9 ? r[i] : t[static_cast<Eigen::Index>(i - 9)];
      const double slack = std::max(options.margin * (d.max[i] - d.min[i]), i < 9 ? 0.02 : options.min_slack_mm);
      if (v < d.min[i] - slack || v > d.max[i] + slack)
        check.reasons.push_back(Line(i < 9 ? "%s = %.3f (trained %.3f..%.3f)" : "%s = %.1f mm (trained %.1f..%.1f)",
                                     kValueNames[i], v, d.min[i], d.max[i]));
    }
    if (d.image_mean_rgb && d.image_mean_std_rgb) {
      const char* const channel[3] = {"red", "green", "blue"};
      for (size_t c = 0; c < 3; ++c) {
        const double mean = (*d.image_mean_rgb)[c], sd = std::max((*d.image_mean_std_rgb)[c], 1.0);
        if (std::abs(p.image_mean_rgb[c] - mean) > options.image_sigma * sd)
          check.reasons.push_back(Line("image %s mean %.1f (trained %.1f +- %.1f)", channel[c], p.image_mean_rgb[c],
                                       mean, sd));
      }
    }
  }
  check.outside = !check.reasons.empty();
  return check;
}

}  // namespace twinlabel
