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

const char* GapReasonName(GapReason reason) {
  switch (reason) {
    case GapReason::kNoContent: return "no_content";
    case GapReason::kNotFound: return "not_found";
    case GapReason::kUnreached: return "unreached";
  }
  return "not_found";
}

std::vector<TrackGapSpan> GapSpans(const std::vector<LostFrame>& frames) {
  std::vector<TrackGapSpan> out;
  for (const LostFrame& f : frames) {
    if (!out.empty() && out.back().reason == f.reason && out.back().last + 1 == f.index) {
      out.back().last = f.index;
    } else {
      out.push_back({f.index, f.index, f.reason});
    }
  }
  return out;
}

}  // namespace twinlabel
