#include "tracking/track_fusion.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace twinlabel {
namespace {

Rigid3 PivotFrame(const Eigen::Vector3d& pivot_in_twin) { return Rigid3(Eigen::Quaterniond::Identity(), pivot_in_twin); }

// The track's frames by index, with the drift correction applied when the track reached the far keyframe.
struct PreparedTrack {
  std::map<int64_t, TrackedPose> by_index;
  bool reached = false;
  double residual_mm = -1.0;
};

PreparedTrack PrepareTrack(const std::vector<TrackedPose>& track, int64_t near_key, int64_t far_key,
                           const Rigid3& far_pose, const FusionOptions& options) {
  PreparedTrack out;
  const TrackedPose* at_far = nullptr;
  int64_t restart = near_key;  // the last restart before the arrival (the near keyframe when none)
  for (const TrackedPose& p : track) {
    if (p.index == far_key) at_far = &p;
    else if (p.quality.relocalised) restart = p.index;
    out.by_index[p.index] = p;
  }
  if (at_far == nullptr) return out;
  out.reached = true;
  out.residual_mm = PoseDifferenceMm(at_far->cam_from_twin, far_pose, options.pivot_in_twin, options.twin_radius_mm);
  const double angle = RotationDistance(at_far->cam_from_twin, far_pose);
  const Rigid3 pivot = PivotFrame(options.pivot_in_twin);
  // In the pivot-centred twin frame: far_pose = track_far * correction.
  const Rigid3 correction = pivot.Inverse() * at_far->cam_from_twin.Inverse() * far_pose * pivot;
  const bool correct = options.drift_correction && out.residual_mm <= options.max_correction_mm &&
                       angle <= options.max_correction_rad;
  const double offset = restart == near_key ? 0.0 : options.restart_error_frames;
  const double span = offset + static_cast<double>(std::llabs(far_key - restart));
  const bool towards_far = far_key > near_key;
  for (auto& [index, p] : out.by_index) {
    if (!correct) continue;
    const bool after_restart = towards_far ? index >= restart : index <= restart;
    if (!after_restart || span <= 0) continue;
    const double s = std::clamp((offset + static_cast<double>(std::llabs(index - restart))) / span, 0.0, 1.0);
    const Rigid3 partial = InterpolateScrew(Rigid3::Identity(), correction, s);
    p.cam_from_twin = p.cam_from_twin * pivot * partial * pivot.Inverse();
  }
  if (!correct) {
    // An uncorrectable residual means the track went wrong somewhere: scale its confidence down.
    for (auto& [index, p] : out.by_index) p.quality.confidence *= 0.5;
  }
  return out;
}

}  // namespace

bool FusionOptions::Check() const {
  return max_correction_mm >= 0 && max_correction_rad >= 0 && restart_error_frames >= 0 &&
         max_interpolated_frames >= -1 &&
         interpolated_confidence >= 0 &&
         interpolated_confidence <= 1 && disagreement_scale_mm > 0 && twin_radius_mm > 0 && pivot_in_twin.allFinite();
}

Rigid3 InterpolateAboutPivot(const Rigid3& a, const Rigid3& b, double s, const Eigen::Vector3d& pivot_in_twin) {
  const Rigid3 pivot = PivotFrame(pivot_in_twin);
  return Interpolate(a * pivot, b * pivot, s) * pivot.Inverse();
}

double PoseDifferenceMm(const Rigid3& a, const Rigid3& b, const Eigen::Vector3d& pivot_in_twin, double radius_mm) {
  const double dt = ((a * pivot_in_twin) - (b * pivot_in_twin)).norm();
  // Mean |omega x p| over a sphere of radius r is |omega| r pi / 4.
  const double dr = RotationDistance(a, b) * radius_mm * M_PI / 4.0;
  return std::sqrt(dt * dt + dr * dr);
}

IntervalFusionResult FuseInterval(const IntervalTracks& tracks, const FusionOptions& options) {
  if (!options.Check()) throw std::invalid_argument("FuseInterval: invalid FusionOptions");
  if (tracks.k1 <= tracks.k0) throw std::invalid_argument("FuseInterval: k1 must be greater than k0");
  IntervalFusionResult result;
  const PreparedTrack fwd = PrepareTrack(tracks.forward, tracks.k0, tracks.k1, tracks.pose1, options);
  const PreparedTrack bwd = PrepareTrack(tracks.backward, tracks.k1, tracks.k0, tracks.pose0, options);
  result.forward_reached = fwd.reached;
  result.backward_reached = bwd.reached;
  result.forward_residual_mm = fwd.residual_mm;
  result.backward_residual_mm = bwd.residual_mm;

  const double span = static_cast<double>(tracks.k1 - tracks.k0);
  std::vector<std::optional<PropagatedPose>> slots(static_cast<size_t>(tracks.k1 - tracks.k0 - 1));
  for (int64_t i = tracks.k0 + 1; i < tracks.k1; ++i) {
    auto f = fwd.by_index.find(i);
    auto b = bwd.by_index.find(i);
    const bool has_f = f != fwd.by_index.end();
    const bool has_b = b != bwd.by_index.end();
    if (!has_f && !has_b) continue;
    PropagatedPose out;
    out.index = i;
    if (has_f && has_b) {
      const double s = static_cast<double>(i - tracks.k0) / span;
      const double wf = (1.0 - s) * std::max(f->second.quality.confidence, 1e-6);
      const double wb = s * std::max(b->second.quality.confidence, 1e-6);
      const double alpha = wb / (wf + wb);
      out.cam_from_twin =
          InterpolateAboutPivot(f->second.cam_from_twin, b->second.cam_from_twin, alpha, options.pivot_in_twin);
      out.provenance = PoseProvenance::kFused;
      const FrameQuality& qf = alpha < 0.5 ? f->second.quality : b->second.quality;
      out.quality = qf;
      const double disagreement = PoseDifferenceMm(f->second.cam_from_twin, b->second.cam_from_twin,
                                                   options.pivot_in_twin, options.twin_radius_mm);
      const double confidence = (1.0 - alpha) * f->second.quality.confidence + alpha * b->second.quality.confidence;
      const double d = disagreement / options.disagreement_scale_mm;
      out.quality.disagreement_mm = disagreement;
      out.quality.confidence = std::clamp(confidence / (1.0 + d * d), 0.0, 1.0);
      ++result.num_fused;
    } else if (has_f) {
      out.cam_from_twin = f->second.cam_from_twin;
      out.provenance = PoseProvenance::kTrackedForward;
      out.quality = f->second.quality;
      ++result.num_forward_only;
    } else {
      out.cam_from_twin = b->second.cam_from_twin;
      out.provenance = PoseProvenance::kTrackedBackward;
      out.quality = b->second.quality;
      ++result.num_backward_only;
    }
    slots[static_cast<size_t>(i - tracks.k0 - 1)] = out;
  }

  std::vector<char> blank(slots.size(), 0);
  for (int64_t f : tracks.no_content)
    if (f > tracks.k0 && f < tracks.k1) blank[static_cast<size_t>(f - tracks.k0 - 1)] = 1;
  std::vector<LostFrame> lost;
  // Each run of empty slots is bridged between the pose before it (or k0) and the pose after it (or k1) when it is
  // short and every frame in it has content; otherwise its frames are lost.
  size_t i = 0;
  while (i < slots.size()) {
    if (slots[i]) { ++i; continue; }
    size_t j = i;
    bool has_blank = false;
    while (j < slots.size() && !slots[j]) has_blank |= blank[j++] != 0;
    const bool short_run = options.max_interpolated_frames < 0 ||
                           static_cast<int64_t>(j - i) <= static_cast<int64_t>(options.max_interpolated_frames);
    if (options.interpolate_gaps && short_run && !has_blank) {
      const int64_t left_index = tracks.k0 + static_cast<int64_t>(i);  // frame before the gap
      const int64_t right_index = tracks.k0 + static_cast<int64_t>(j) + 1;  // frame after the gap
      const Rigid3 left = i == 0 ? tracks.pose0 : slots[i - 1]->cam_from_twin;
      const Rigid3 right = j == slots.size() ? tracks.pose1 : slots[j]->cam_from_twin;
      for (size_t g = i; g < j; ++g) {
        const int64_t index = tracks.k0 + static_cast<int64_t>(g) + 1;
        const double s = static_cast<double>(index - left_index) / static_cast<double>(right_index - left_index);
        PropagatedPose out;
        out.index = index;
        out.cam_from_twin = InterpolateAboutPivot(left, right, s, options.pivot_in_twin);
        out.provenance = PoseProvenance::kInterpolated;
        out.quality.confidence = options.interpolated_confidence;
        slots[g] = out;
        ++result.num_interpolated;
      }
    } else {
      for (size_t g = i; g < j; ++g)
        lost.push_back({tracks.k0 + static_cast<int64_t>(g) + 1, blank[g] ? GapReason::kNoContent : GapReason::kNotFound});
    }
    i = j;
  }
  result.num_lost = static_cast<int>(lost.size());
  result.gaps = GapSpans(lost);
  for (auto& slot : slots) {
    if (slot) result.poses.push_back(*slot);
  }
  return result;
}

std::vector<PropagatedPose> OpenEndPoses(const std::vector<TrackedPose>& track, bool forward) {
  std::vector<PropagatedPose> out;
  out.reserve(track.size());
  for (const TrackedPose& p : track) {
    PropagatedPose q;
    q.index = p.index;
    q.cam_from_twin = p.cam_from_twin;
    q.provenance = forward ? PoseProvenance::kTrackedForward : PoseProvenance::kTrackedBackward;
    q.quality = p.quality;
    out.push_back(q);
  }
  std::sort(out.begin(), out.end(), [](const PropagatedPose& a, const PropagatedPose& b) { return a.index < b.index; });
  return out;
}

std::vector<TrackGapSpan> OpenEndGaps(const std::vector<TrackedPose>& track, const std::vector<LostFrame>& lost,
                                      int64_t first, int64_t last) {
  std::map<int64_t, GapReason> reason;
  for (int64_t f = first; f <= last; ++f) reason[f] = GapReason::kUnreached;
  for (const TrackedPose& p : track) reason.erase(p.index);
  for (const LostFrame& l : lost) {
    auto it = reason.find(l.index);
    if (it != reason.end()) it->second = l.reason;
  }
  std::vector<LostFrame> frames;
  frames.reserve(reason.size());
  for (const auto& [index, r] : reason) frames.push_back({index, r});
  return GapSpans(frames);
}

}  // namespace twinlabel
