#pragma once
// Which frames of a sequence go into a dataset export: frames with a pose (keyframe poses win over computed
// ones), minus frames under unresolved flags, thinned by stride and restricted to ranges and surgical phases.
#include <cstdint>
#include <optional>
#include <vector>

#include "labelling/project_store.h"

namespace twinlabel {

struct ExportFilter {
  int64_t stride = 1;                   // keep frames whose offset from `first` is a multiple of stride
  int64_t first = 0;                    // inclusive frame range
  int64_t last = std::numeric_limits<int64_t>::max();
  bool include_flagged = false;         // keep frames under OPEN flags (excluded ranges are always dropped)
  std::vector<SurgicalPhase> phases;    // empty = all; a frame's phase is that of the last keyframe at or before it
  bool Check() const { return stride > 0 && first >= 0 && last >= first; }
};

struct ExportFrame {
  int64_t frame = 0;
  Rigid3 cam_from_twin;
  PoseSource source = PoseSource::kManual;
  PoseQuality quality;
  bool is_keyframe = false;
  SurgicalPhase phase = SurgicalPhase::kNone;
};

struct ExportSelection {
  std::vector<ExportFrame> frames;      // ascending frame order
  int64_t excluded_flagged = 0;         // dropped by open flags
  int64_t excluded_review = 0;          // dropped by ranges a reviewer excluded
};

StatusOr<ExportSelection> SelectExportFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                             const ExportFilter& filter);

}  // namespace twinlabel
