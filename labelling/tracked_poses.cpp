#include "labelling/tracked_poses.h"

#include "tracking/track_fusion.h"

namespace twinlabel {

PoseSource PoseSourceFromProvenance(PoseProvenance provenance) {
  switch (provenance) {
    case PoseProvenance::kKeyframe: return PoseSource::kManual;
    case PoseProvenance::kTrackedForward: return PoseSource::kTrackedForward;
    case PoseProvenance::kTrackedBackward: return PoseSource::kTrackedBackward;
    case PoseProvenance::kFused: return PoseSource::kFused;
    case PoseProvenance::kInterpolated: return PoseSource::kInterpolated;
  }
  return PoseSource::kFused;
}

PoseQuality PoseQualityFromFrameQuality(const FrameQuality& quality) {
  PoseQuality q;
  q.inliers = quality.inliers;
  q.inlier_ratio = quality.inlier_ratio;
  q.reprojection_px = quality.median_reprojection_px;
  q.visible_fraction = quality.visible_fraction;
  q.confidence = quality.confidence;
  if (quality.disagreement_mm >= 0) q.disagreement_mm = quality.disagreement_mm;
  q.reacquired = quality.relocalised;
  return q;
}

FramePose ToFramePose(const PropagatedPose& pose) {
  FramePose p;
  p.frame = pose.index;
  p.cam_from_twin = pose.cam_from_twin;
  p.source = PoseSourceFromProvenance(pose.provenance);
  p.quality = PoseQualityFromFrameQuality(pose.quality);
  if (pose.provenance == PoseProvenance::kInterpolated) {
    // No tracking measured an interpolated pose: keep only its confidence.
    const double confidence = p.quality.confidence;
    p.quality = PoseQuality{};
    p.quality.confidence = confidence;
  }
  return p;
}

std::vector<FramePose> ToFramePoses(const std::vector<PropagatedPose>& poses) {
  std::vector<FramePose> out;
  out.reserve(poses.size());
  for (const PropagatedPose& p : poses) out.push_back(ToFramePose(p));
  return out;
}

std::vector<TrackArrival> ArrivalsOfInterval(int64_t k0, const Rigid3& pose0, int64_t k1, const Rigid3& pose1,
                                             const std::vector<TrackedPose>& forward,
                                             const std::vector<TrackedPose>& backward,
                                             const Eigen::Vector3d& pivot_in_twin, double twin_radius_mm) {
  std::vector<TrackArrival> out;
  auto add = [&](const std::vector<TrackedPose>& track, int64_t from, int64_t at, const Rigid3& key_pose) {
    for (auto it = track.rbegin(); it != track.rend(); ++it) {
      if (it->index != at) continue;
      TrackArrival a;
      a.keyframe = at;
      a.from_keyframe = from;
      a.cam_from_twin = it->cam_from_twin;
      a.residual_mm = PoseDifferenceMm(it->cam_from_twin, key_pose, pivot_in_twin, twin_radius_mm);
      out.push_back(a);
      return;
    }
  };
  add(backward, k1, k0, pose0);
  add(forward, k0, k1, pose1);
  return out;
}

}  // namespace twinlabel
