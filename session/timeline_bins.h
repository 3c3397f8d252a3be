#pragma once
// The timeline's lanes aggregated per screen column, so that drawing a sequence of 300,000 frames costs what
// drawing 300 does: each column of the visible frame range holds what its frames have (a keyframe, the provenance
// of the first pose, a tracking gap, a re-acquired frame, an open flag, a weak span, an observed contour), and runs
// of equal columns become one rectangle. The whole sequence at minimap width is the same computation. ImGui-free
// (tested); the timeline panel colours the codes.
#include <cstdint>
#include <map>
#include <vector>

#include "labelling/pose_spans.h"
#include "labelling/project_types.h"

namespace twinlabel {

// Coverage codes of a column: no pose, a keyframe, else the first stored pose's source (kCoverageSource + source).
inline constexpr int kCoverageNone = 0;
inline constexpr int kCoverageKeyframe = 1;
inline constexpr int kCoverageSource = 2;
// Gap codes: none, frames without content, the twin lost.
inline constexpr int kGapNone = 0;
inline constexpr int kGapNoContent = 1;
inline constexpr int kGapLost = 2;

// What the timeline shows, by frame. Maps and sorted vectors are the Session's; intervals are inclusive.
struct TimelineInputs {
  const std::map<int64_t, KeyframeRecord>* keyframes = nullptr;
  const std::map<int64_t, FramePose>* poses = nullptr;
  const std::vector<TrackGap>* gaps = nullptr;
  const std::vector<AnomalyRecord>* flags = nullptr;  // the open ones
  const std::vector<FrameSpan>* weak_spans = nullptr;
  const std::vector<int64_t>* reacquired = nullptr;   // sorted frame indices
  const std::vector<int64_t>* contour_frames = nullptr;  // sorted frame indices with observed contours
};

// One value per column of the frame range [first, last] spread over `columns` screen columns.
struct TimelineBins {
  int64_t first = 0, last = -1;
  int columns = 0;
  // Column c covers frames [FirstFrame(c), LastFrame(c)] (one frame over several columns when zoomed in far).
  int64_t FirstFrame(int c) const;
  int64_t LastFrame(int c) const;
  // The last and the first column that hold a frame (clamped to the range; the same unless zoomed in far).
  int ColumnOf(int64_t frame) const;
  int FirstColumnOf(int64_t frame) const;
  std::vector<int> coverage;                // kCoverage* codes
  std::vector<int> gap;                     // kGap* codes
  std::vector<uint8_t> keyframe, reacquired, flag, weak, contour;  // 0/1
};

// Aggregates the inputs over [first, last] at `columns` columns. Cost: O(columns x log(frames)) for the maps and
// sorted frame lists, O(intervals + columns) for gaps, flags and spans.
TimelineBins AggregateTimeline(const TimelineInputs& in, int64_t first, int64_t last, int columns);

// A run of equal non-zero columns [x0, x1) with its code: what is drawn as one rectangle.
struct TimelineRun {
  int x0 = 0, x1 = 0;
  int code = 0;
};
std::vector<TimelineRun> TimelineRuns(const std::vector<int>& codes);
std::vector<TimelineRun> TimelineRuns(const std::vector<uint8_t>& codes);

// The sorted frames of `poses` whose pose was re-acquired after the twin was lost.
std::vector<int64_t> ReacquiredFrames(const std::map<int64_t, FramePose>& poses);

// The visible range after the wheel zooms by `factor` (< 1: in) about frame `anchor`, kept inside [0, n) with at
// least min_span frames; and after panning by `shift` frames. Returns (first, last).
std::pair<int64_t, int64_t> ZoomTimelineRange(int64_t first, int64_t last, int64_t n, double anchor, double factor,
                                              int64_t min_span = 10);
std::pair<int64_t, int64_t> PanTimelineRange(int64_t first, int64_t last, int64_t n, int64_t shift);

}  // namespace twinlabel
