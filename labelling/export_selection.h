#pragma once
// Which frames of a sequence go into a dataset export: by default only frames whose label the image supports.
// Frames with a pose (keyframe poses win over computed ones), thinned by stride and restricted to ranges and surgical
// phases, minus frames inside tracking gaps, under a reviewer's exclusion, under open flags (frame-content flags such
// as black_frames or smoke first), with an interpolated pose or with a tracked pose under the confidence floor.
// Every frame left out is accounted for, in ranges, with one reason.
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "labelling/project_store.h"

namespace twinlabel {

struct ExportFilter {
  int64_t stride = 1;                   // keep frames whose offset from `first` is a multiple of stride
  int64_t first = 0;                    // inclusive frame range
  int64_t last = std::numeric_limits<int64_t>::max();
  bool include_flagged = false;         // keep frames under OPEN flags (excluded ranges are always dropped)
  std::vector<SurgicalPhase> phases;    // empty = all; a frame's phase is that of the last keyframe at or before it
  // Keep interpolated poses. Off by default: an interpolated pose was bridged where the tracker found nothing, so
  // no image supports it, however short its span (the tracker also gives them confidence 0.1).
  bool include_interpolated = false;
  // Tracked, fused or registered poses with a measured confidence under this are left out (0 keeps all). Keyframes,
  // poses without a measured confidence and (with include_interpolated) interpolated poses are not judged by it.
  double min_confidence = 0.2;
  bool Check() const {
    return stride > 0 && first >= 0 && last >= first && min_confidence >= 0 && min_confidence <= 1;
  }
};

struct ExportFrame {
  int64_t frame = 0;
  Rigid3 cam_from_twin;
  PoseSource source = PoseSource::kManual;
  PoseQuality quality;
  bool is_keyframe = false;
  SurgicalPhase phase = SurgicalPhase::kNone;
};

// Why a frame was left out. Stable names used in the manifests:
//   "no_pose"            the frame has no pose (not tracked, no keyframe)
//   "tracking_gap"       inside a span tracking gave no pose (detail: the gap's reason, e.g. "no_content")
//   "reviewer_excluded"  under a flag a reviewer marked excluded (always left out)
//   "flag:<type>"        under an open flag of that type, e.g. "flag:black_frames" (kept with include_flagged)
//   "interpolated"       an interpolated pose (kept with include_interpolated)
//   "low_confidence"     a computed pose with confidence under min_confidence
struct ExcludedRange {
  int64_t first = 0;       // inclusive
  int64_t last = 0;        // inclusive
  int64_t frames = 0;      // frames of the range considered (on the stride, in the phases)
  std::string reason;
  std::string detail;      // tracking_gap: the gap's reason; else empty
};

// What one sequence's selection considered and left out.
struct ExportExclusions {
  std::string sequence;
  int64_t frames_considered = 0;  // frames in range, on the stride and in the phases
  int64_t frames_selected = 0;
  std::vector<ExcludedRange> ranges;          // ascending; consecutive considered frames with one reason merge
  std::map<std::string, int64_t> counts;      // frames per reason
  bool content_checked = false;  // `check` decoded the video (frame-content flags exist for it)
};

struct ExportSelection {
  std::vector<ExportFrame> frames;      // ascending frame order
  int64_t excluded_flagged = 0;         // frames with a pose dropped by open flags ("flag:<type>")
  int64_t excluded_review = 0;          // frames with a pose dropped by ranges a reviewer excluded
  ExportExclusions exclusions;
};

StatusOr<ExportSelection> SelectExportFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                             const ExportFilter& filter);

// The exclusion record written with every export format (excluded.json, and "excluded" in the regression
// manifest): the rules, totals per reason, and per sequence its counts and ranges.
nlohmann::json ExclusionsJson(const std::vector<ExportExclusions>& sequences, const ExportFilter& filter);

}  // namespace twinlabel
