#include "session/timeline_bins.h"

#include <algorithm>
#include <cmath>

namespace twinlabel {
namespace {

template <typename Map>
bool MapHasIn(const Map& m, int64_t a, int64_t b) {
  auto it = m.lower_bound(a);
  return it != m.end() && it->first <= b;
}

bool SortedHasIn(const std::vector<int64_t>& v, int64_t a, int64_t b) {
  auto it = std::lower_bound(v.begin(), v.end(), a);
  return it != v.end() && *it <= b;
}

// Sets codes[c] = code for the columns an inclusive frame interval covers (keeping a higher code already there).
template <typename T>
void MarkInterval(const TimelineBins& bins, int64_t first, int64_t last, T code, std::vector<T>& codes) {
  if (last < bins.first || first > bins.last) return;
  const int c0 = bins.FirstColumnOf(std::max(first, bins.first)), c1 = bins.ColumnOf(std::min(last, bins.last));
  for (int c = c0; c <= c1; ++c) codes[c] = std::max(codes[c], code);
}

template <typename T>
std::vector<TimelineRun> Runs(const std::vector<T>& codes) {
  std::vector<TimelineRun> out;
  for (int x = 0; x < static_cast<int>(codes.size());) {
    const int code = static_cast<int>(codes[x]);
    int end = x + 1;
    while (end < static_cast<int>(codes.size()) && static_cast<int>(codes[end]) == code) ++end;
    if (code != 0) out.push_back({x, end, code});
    x = end;
  }
  return out;
}

}  // namespace

int64_t TimelineBins::FirstFrame(int c) const {
  const double span = static_cast<double>(last - first + 1);
  return first + static_cast<int64_t>(std::floor(c * span / columns));
}

int64_t TimelineBins::LastFrame(int c) const {
  return std::max(FirstFrame(c), c + 1 >= columns ? last : FirstFrame(c + 1) - 1);
}

int TimelineBins::ColumnOf(int64_t frame) const {
  // The last column whose first frame is at or before `frame` (FirstFrame does not decrease with c).
  frame = std::clamp(frame, first, last);
  int lo = 0, hi = columns - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (FirstFrame(mid) <= frame) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

int TimelineBins::FirstColumnOf(int64_t frame) const {
  frame = std::clamp(frame, first, last);
  const int c = ColumnOf(frame);
  if (FirstFrame(c) != frame) return c;  // the column started before the frame and holds it
  int lo = 0, hi = c;                    // the first of the columns that start at the frame
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (FirstFrame(mid) >= frame) hi = mid;
    else lo = mid + 1;
  }
  return lo;
}

TimelineBins AggregateTimeline(const TimelineInputs& in, int64_t first, int64_t last, int columns) {
  TimelineBins b;
  b.first = first;
  b.last = std::max(first, last);
  b.columns = std::max(columns, 1);
  const size_t n = static_cast<size_t>(b.columns);
  b.coverage.assign(n, kCoverageNone);
  b.gap.assign(n, kGapNone);
  b.keyframe.assign(n, 0);
  b.reacquired.assign(n, 0);
  b.flag.assign(n, 0);
  b.weak.assign(n, 0);
  b.contour.assign(n, 0);
  for (int c = 0; c < b.columns; ++c) {
    const int64_t a = b.FirstFrame(c), z = b.LastFrame(c);
    if (in.keyframes && MapHasIn(*in.keyframes, a, z)) {
      b.keyframe[c] = 1;
      b.coverage[c] = kCoverageKeyframe;
    } else if (in.poses) {
      if (auto p = in.poses->lower_bound(a); p != in.poses->end() && p->first <= z)
        b.coverage[c] = kCoverageSource + static_cast<int>(p->second.source);
    }
    if (in.reacquired && SortedHasIn(*in.reacquired, a, z)) b.reacquired[c] = 1;
    if (in.contour_frames && SortedHasIn(*in.contour_frames, a, z)) b.contour[c] = 1;
  }
  if (in.gaps)
    for (const TrackGap& g : *in.gaps)
      MarkInterval(b, g.first, g.last, g.reason == "no_content" ? kGapNoContent : kGapLost, b.gap);
  if (in.flags)
    for (const AnomalyRecord& f : *in.flags) MarkInterval(b, f.first, f.last, uint8_t{1}, b.flag);
  if (in.weak_spans)
    for (const FrameSpan& s : *in.weak_spans) MarkInterval(b, s.first, s.last, uint8_t{1}, b.weak);
  return b;
}

std::vector<TimelineRun> TimelineRuns(const std::vector<int>& codes) { return Runs(codes); }
std::vector<TimelineRun> TimelineRuns(const std::vector<uint8_t>& codes) { return Runs(codes); }

std::vector<int64_t> ReacquiredFrames(const std::map<int64_t, FramePose>& poses) {
  std::vector<int64_t> out;
  for (const auto& [frame, pose] : poses)
    if (pose.quality.reacquired) out.push_back(frame);
  return out;
}

std::pair<int64_t, int64_t> ZoomTimelineRange(int64_t first, int64_t last, int64_t n, double anchor, double factor,
                                              int64_t min_span) {
  n = std::max<int64_t>(n, 1);
  const double span = static_cast<double>(last - first + 1);
  const double new_span = std::clamp(span * factor, static_cast<double>(std::min(min_span, n)), static_cast<double>(n));
  const double start = anchor - (anchor - first) * new_span / span;
  const int64_t len = static_cast<int64_t>(std::llround(new_span));
  const int64_t f = std::clamp<int64_t>(static_cast<int64_t>(std::llround(start)), 0, n - len);
  return {f, f + len - 1};
}

std::pair<int64_t, int64_t> PanTimelineRange(int64_t first, int64_t last, int64_t n, int64_t shift) {
  const int64_t len = last - first;
  const int64_t f = std::clamp<int64_t>(first + shift, 0, std::max<int64_t>(n - 1 - len, 0));
  return {f, f + len};
}

}  // namespace twinlabel
