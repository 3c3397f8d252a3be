#pragma once
// Whether a pose network's prediction lies within what it was trained on (the card's training_distribution): a
// model used on another anatomy, camera or procedure predicts poses outside its training labels' range, sees
// images unlike its training images, or gives a rotation far from orthonormal. `register learned` and the
// learned batch flag such frames so the pose is not trusted silently.
#include <string>
#include <vector>

#include "tracking/pose_network.h"

namespace twinlabel {

struct TrainingRangeOptions {
  // A translation value is outside when it lies beyond the training labels' [min, max] widened on each side by
  // this fraction of the range, and by at least min_slack_mm (a value the training set held constant). The
  // rotation is outside when its geodesic angle from the labels' mean rotation exceeds their largest angle by
  // this fraction of it, and by at least min_slack_deg. (Cards without the rotation spread: each R entry's range.)
  double margin = 0.25;
  double min_slack_mm = 2.0;
  double min_slack_deg = 5.0;
  // An image whose mean in a channel is this many standard deviations from the training images' is outside.
  double image_sigma = 4.0;
  // Frobenius distance of the raw rotation output to the nearest rotation above which the prediction is flagged
  // (a rotation matrix has norm sqrt(3)).
  double max_orthonormality = 0.3;
  bool Check() const;
};

struct TrainingRangeCheck {
  bool distribution_known = false;   // the card has a training_distribution (older cards: only orthonormality)
  bool outside = false;
  std::vector<std::string> reasons;  // one line per value outside, e.g. "t_z = 412.0 mm (trained 80.1..160.3)"
};

// Checks prediction `p` of a network with card `card`; the pose compared is p.network_pose (the card's frame).
TrainingRangeCheck CheckTrainingRange(const PoseNetworkCard& card, const PoseNetworkPrediction& p,
                                      const TrainingRangeOptions& options = {});

}  // namespace twinlabel
