#include "tracking/track_types.h"

namespace twinlabel {

const char* ProvenanceName(PoseProvenance provenance) {
  switch (provenance) {
    case PoseProvenance::kKeyframe: return "keyframe";
    case PoseProvenance::kTrackedForward: return "tracked_forward";
    case PoseProvenance::kTrackedBackward: return "tracked_backward";
    case PoseProvenance::kFused: return "fused";
    case PoseProvenance::kInterpolated: return "interpolated";
  }
  return "interpolated";
}

std::optional<PoseProvenance> ProvenanceFromName(const std::string& name) {
  for (PoseProvenance p : {PoseProvenance::kKeyframe, PoseProvenance::kTrackedForward,
                           PoseProvenance::kTrackedBackward, PoseProvenance::kFused, PoseProvenance::kInterpolated}) {
    if (name == ProvenanceName(p)) return p;
  }
  return std::nullopt;
}

}  // namespace twinlabel
