#pragma once
// Bridge from tracking's results (tracking/track_types.h) to stored per-frame poses. Tracking code cannot see
// the store (layering), so whoever runs a tracking job converts with these and calls
// ProjectStore::WriteFramePoses once per batch (one transaction).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "labelling/project_types.h"
#include "tracking/track_types.h"

namespace twinlabel {

// kKeyframe -> kManual; the other provenances keep their names.
PoseSource PoseSourceFromProvenance(PoseProvenance provenance);
// Copies inliers, inlier ratio, median reprojection error, visible fraction, confidence and (fused frames)
// the forward/backward disagreement.
PoseQuality PoseQualityFromFrameQuality(const FrameQuality& quality);
FramePose ToFramePose(const PropagatedPose& pose);
std::vector<FramePose> ToFramePoses(const std::vector<PropagatedPose>& poses);
// The arrivals of one interval k0 < k1: the forward track's pose at k1 and the backward track's at k0, where
// each got there; residuals against the keyframe poses as PoseDifferenceMm about `pivot_in_twin`.
std::vector<TrackArrival> ArrivalsOfInterval(int64_t k0, const Rigid3& pose0, int64_t k1, const Rigid3& pose1,
                                             const std::vector<TrackedPose>& forward,
                                             const std::vector<TrackedPose>& backward,
                                             const Eigen::Vector3d& pivot_in_twin, double twin_radius_mm);

}  // namespace twinlabel
