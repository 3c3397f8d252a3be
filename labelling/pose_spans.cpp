#include "labelling/pose_spans.h"

#include <cmath>

namespace twinlabel {
namespace {

// 1: interpolated, 2: low confidence, 3: both, 0: not weak.
int WeakKind(const FramePose& p, const WeakSpanOptions& o) {
  int kind = 0;
  if (p.source == PoseSource::kInterpolated) kind |= 1;
  if (!std::isnan(p.quality.confidence) && p.quality.confidence < o.min_confidence) kind |= 2;
  return kind;
}

const char* ReasonOf(int kinds) {
  if (kinds == 1) return "interpolated";
  if (kinds == 2) return "low confidence";
  return "interpolated, low confidence";
}

}  // namespace

std::vector<FrameSpan> WeakPoseSpans(const std::map<int64_t, FramePose>& poses,
                                     const std::map<int64_t, KeyframeRecord>& keyframes,
                                     const WeakSpanOptions& options) {
  std::vector<FrameSpan> spans;
  int kinds = 0;
  auto close = [&spans, &kinds]() {
    if (kinds != 0) spans.back().reason = ReasonOf(kinds);
    kinds = 0;
  };
  for (const auto& entry : poses) {
    const FramePose& p = entry.second;
    const int kind = keyframes.count(entry.first) ? 0 : WeakKind(p, options);
    if (kind == 0) {
      close();
      continue;
    }
    if (kinds != 0 && spans.back().last == entry.first - 1) {
      spans.back().last = entry.first;
    } else {
      close();
      spans.push_back({entry.first, entry.first, ""});
    }
    kinds |= kind;
  }
  close();
  return spans;
}

std::optional<FrameSpan> NextSpan(const std::vector<FrameSpan>& spans, int64_t frame, bool forward) {
  if (forward) {
    for (const FrameSpan& s : spans)
      if (s.first > frame) return s;
    return std::nullopt;
  }
  for (auto it = spans.rbegin(); it != spans.rend(); ++it)
    if (it->first < frame) return *it;
  return std::nullopt;
}

}  // namespace twinlabel
