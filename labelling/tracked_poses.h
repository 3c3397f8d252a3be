#pragma once
// Bridge from tracking's results (tracking/track_types.h) to stored per-frame poses. Tracking code cannot see
// the store (layering), so whoever runs a tracking job converts with these and calls
// ProjectStore::WriteFramePoses once per batch (one transaction).
#include <vector>

#include "labelling/project_types.h"
#include "tracking/track_types.h"

namespace twinlabel {

// kKeyframe -> kManual; the other provenances keep their names.
PoseSource PoseSourceFromProvenance(PoseProvenance provenance);
// Copies inliers, inlier ratio, median reprojection error, visible fraction and confidence.
PoseQuality PoseQualityFromFrameQuality(const FrameQuality& quality);
FramePose ToFramePose(const PropagatedPose& pose);
std::vector<FramePose> ToFramePoses(const std::vector<PropagatedPose>& poses);

}  // namespace twinlabel
