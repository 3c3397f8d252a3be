#pragma once
// Colours of pose provenance, shared by the timeline coverage bar, the plots and the status bar (ImGui ABGR).
#include <imgui.h>

#include "labelling/project_types.h"

namespace twinlabel::ui {

inline ImU32 ProvenanceColor(PoseSource source) {
  switch (source) {
    case PoseSource::kManual: return IM_COL32(255, 200, 40, 255);
    case PoseSource::kTrackedForward: return IM_COL32(60, 160, 255, 255);
    case PoseSource::kTrackedBackward: return IM_COL32(150, 110, 255, 255);
    case PoseSource::kFused: return IM_COL32(70, 200, 120, 255);
    case PoseSource::kInterpolated: return IM_COL32(150, 150, 150, 255);
    case PoseSource::kRegisteredIcp: return IM_COL32(230, 120, 60, 255);
    case PoseSource::kRegisteredLearned: return IM_COL32(230, 90, 180, 255);
    case PoseSource::kImported: return IM_COL32(120, 220, 220, 255);
  }
  return IM_COL32(128, 128, 128, 255);
}
inline constexpr ImU32 kKeyframeColor = IM_COL32(255, 200, 40, 255);
inline constexpr ImU32 kNoPoseColor = IM_COL32(55, 55, 60, 255);
// Timeline marks: tracking gaps (no content / lost), re-acquired frames, open anomaly flags, the scrubber.
inline constexpr ImU32 kGapNoContentColor = IM_COL32(8, 8, 8, 255);
inline constexpr ImU32 kGapLostColor = IM_COL32(215, 45, 45, 255);
inline constexpr ImU32 kReacquiredColor = IM_COL32(250, 220, 40, 255);
inline constexpr ImU32 kFlagColor = IM_COL32(235, 70, 235, 255);
inline constexpr ImU32 kScrubberColor = IM_COL32(255, 80, 80, 255);

}  // namespace twinlabel::ui
