#include "labelling/tracked_poses.h"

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

}  // namespace twinlabel
