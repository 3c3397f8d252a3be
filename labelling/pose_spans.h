#pragma once
// Spans of consecutive frames whose poses deserve a second look: interpolated (bridged without evidence in their
// own images) or tracked with a confidence under a limit. Keyframes are never weak. For walking them in the
// workstation (next / previous weak span) and in reports.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "labelling/project_types.h"

namespace twinlabel {

struct FrameSpan {
  int64_t first = 0;   // 0-based frame indices, inclusive
  int64_t last = 0;
  std::string reason;  // "interpolated", "low confidence" or "interpolated, low confidence"
};

struct WeakSpanOptions {
  double min_confidence = 0.5;  // a stored confidence below this (0..1) is weak; NaN (not measured) is not
  bool Check() const { return min_confidence >= 0 && min_confidence <= 1; }
};

// The weak spans of one sequence, ordered by first frame; a span breaks where a frame is missing, a keyframe, or
// not weak.
std::vector<FrameSpan> WeakPoseSpans(const std::map<int64_t, FramePose>& poses,
                                     const std::map<int64_t, KeyframeRecord>& keyframes,
                                     const WeakSpanOptions& options = {});

// The span to go to from `frame`: forward, the first starting after it; backward, the last starting before it
// (so, from inside a span, its own start first). Spans ordered by first frame.
std::optional<FrameSpan> NextSpan(const std::vector<FrameSpan>& spans, int64_t frame, bool forward);

}  // namespace twinlabel
