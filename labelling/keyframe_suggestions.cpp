#include "labelling/keyframe_suggestions.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twinlabel {
namespace {

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

}  // namespace

std::vector<KeyframeSuggestion> SuggestKeyframes(const std::vector<PoseSample>& samples, int64_t frame_count,
                                                 const SuggestionOptions& options) {
  if (!options.Check()) throw std::invalid_argument("SuggestionOptions: inconsistent values");
  std::vector<KeyframeSuggestion> candidates;
  std::vector<int64_t> keyframes;
  for (const PoseSample& s : samples)
    if (s.is_keyframe) keyframes.push_back(s.frame);
  std::sort(keyframes.begin(), keyframes.end());
  const AnomalyOptions& th = options.thresholds;

  // Long or open intervals: the middle of each interval (and the unlabelled ends) by length.
  if (keyframes.empty() && frame_count > 0) {
    candidates.push_back({frame_count / 2, 10.0, "unlabelled"});
  } else if (!keyframes.empty()) {
    const double pref = static_cast<double>(options.preferred_interval);
    if (keyframes.front() > options.min_spacing)
      candidates.push_back({keyframes.front() / 2, static_cast<double>(keyframes.front()) / pref, "long_interval"});
    for (size_t i = 1; i < keyframes.size(); ++i) {
      const int64_t len = keyframes[i] - keyframes[i - 1];
      if (len > options.preferred_interval)
        candidates.push_back({keyframes[i - 1] + len / 2, static_cast<double>(len) / pref, "long_interval"});
    }
    const int64_t tail = frame_count - 1 - keyframes.back();
    if (tail > options.min_spacing)
      candidates.push_back({keyframes.back() + tail / 2, static_cast<double>(tail) / pref, "long_interval"});
  }

  // Per-frame evidence from tracking.
  for (const PoseSample& s : samples) {
    if (s.is_keyframe) continue;
    if (s.forward_t && s.backward_t && s.forward_R && s.backward_R) {
      const double score = std::max((*s.forward_t - *s.backward_t).norm() / th.disagreement_mm,
                                    AngleDeg(*s.forward_R, *s.backward_R) / th.disagreement_deg);
      if (score > 0.5) candidates.push_back({s.frame, score, "track_disagreement"});
    } else if (s.disagreement_mm >= 0) {
      const double score = s.disagreement_mm / th.disagreement_mm;
      if (score > 0.5) candidates.push_back({s.frame, score, "track_disagreement"});
    }
    if (s.is_tracked) {
      double weak = 0;
      if (s.inliers >= 0) weak = std::max(weak, th.min_inliers / std::max(s.inliers, 1.0));
      if (s.reprojection_px >= 0) weak = std::max(weak, s.reprojection_px / th.max_reprojection_px);
      if (s.visible_fraction >= 0) weak = std::max(weak, th.min_visible_fraction / std::max(s.visible_fraction, 1e-3));
      if (weak > 0.5) candidates.push_back({s.frame, weak, "low_confidence"});
    }
  }

  // Greedy selection by score with spacing from keyframes and from already chosen suggestions.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const KeyframeSuggestion& a, const KeyframeSuggestion& b) { return a.score > b.score; });
  std::vector<KeyframeSuggestion> chosen;
  auto far_from = [&](int64_t frame, int64_t other) { return std::llabs(frame - other) >= options.min_spacing; };
  for (const KeyframeSuggestion& c : candidates) {
    if (static_cast<int>(chosen.size()) >= options.max_suggestions) break;
    if (c.frame < 0 || (frame_count > 0 && c.frame >= frame_count)) continue;
    bool ok = std::all_of(keyframes.begin(), keyframes.end(), [&](int64_t k) { return far_from(c.frame, k); });
    ok = ok && std::all_of(chosen.begin(), chosen.end(), [&](const KeyframeSuggestion& s) { return far_from(c.frame, s.frame); });
    if (ok) chosen.push_back(c);
  }
  return chosen;
}

}  // namespace twinlabel
