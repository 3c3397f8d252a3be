#include "session/timeline_bins.h"

#include <gtest/gtest.h>

#include <random>

namespace twinlabel {
namespace {

struct Sequence {
  std::map<int64_t, KeyframeRecord> keyframes;
  std::map<int64_t, FramePose> poses;
  std::vector<TrackGap> gaps;
  std::vector<AnomalyRecord> flags;
  std::vector<FrameSpan> weak;
  std::vector<int64_t> reacquired, contours;
  TimelineInputs Inputs() const {
    return {&keyframes, &poses, &gaps, &flags, &weak, &reacquired, &contours};
  }
};

// A sequence of n frames with keyframes every `every`, tracked poses elsewhere except in gaps, random flags, weak
// spans, re-acquired and contour frames.
Sequence MakeSequence(int64_t n, int64_t every, uint32_t seed) {
  Sequence s;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int64_t> frame(0, n - 1);
  for (int64_t f = 0; f < n; f += every) s.keyframes[f].frame = f;
  for (int g = 0; g < 20; ++g) {
    const int64_t a = frame(rng);
    s.gaps.push_back({a, std::min(n - 1, a + 3 + g), g % 2 ? "no_content" : "lost"});
  }
  std::sort(s.gaps.begin(), s.gaps.end(), [](const TrackGap& a, const TrackGap& b) { return a.first < b.first; });
  for (int64_t f = 0; f < n; ++f) {
    bool in_gap = false;
    for (const TrackGap& g : s.gaps) in_gap |= f >= g.first && f <= g.last;
    if (in_gap || s.keyframes.count(f)) continue;
    FramePose& p = s.poses[f];
    p.frame = f;
    p.source = f % 7 == 0 ? PoseSource::kInterpolated : PoseSource::kFused;
    p.quality.reacquired = f % 997 == 0;
    if (p.quality.reacquired) s.reacquired.push_back(f);
  }
  for (int i = 0; i < 1000; ++i) {
    AnomalyRecord a;
    a.first = frame(rng);
    a.last = std::min(n - 1, a.first + i % 5);
    s.flags.push_back(a);
  }
  for (int i = 0; i < 50; ++i) {
    const int64_t a = frame(rng);
    s.weak.push_back({a, std::min(n - 1, a + 10), "interpolated"});
  }
  for (int64_t f = 5; f < n; f += 4999) s.contours.push_back(f);
  return s;
}

TEST(TimelineBins, MatchAFrameByFrameScanOfEveryColumnZoomedOutAndIn) {
  const Sequence s = MakeSequence(1000, 25, 7);
  const TimelineInputs in = s.Inputs();
  for (auto [first, last, columns] : {std::tuple<int64_t, int64_t, int>{0, 999, 300}, {100, 179, 640},
                                      {0, 999, 1000}, {990, 999, 57}}) {
    const TimelineBins b = AggregateTimeline(in, first, last, columns);
    ASSERT_EQ(b.coverage.size(), static_cast<size_t>(columns));
    EXPECT_EQ(b.FirstFrame(0), first);
    EXPECT_EQ(b.LastFrame(columns - 1), last);
    for (int c = 0; c < columns; ++c) {
      const int64_t a = b.FirstFrame(c), z = b.LastFrame(c);
      ASSERT_LE(a, z);
      int coverage = kCoverageNone, gap = kGapNone;
      bool key = false, re = false, flag = false, weak = false, contour = false;
      for (int64_t f = a; f <= z; ++f) {
        if (s.keyframes.count(f)) key = true;
        if (auto p = s.poses.find(f); p != s.poses.end() && coverage == kCoverageNone)
          coverage = kCoverageSource + static_cast<int>(p->second.source);
        for (const TrackGap& g : s.gaps)
          if (f >= g.first && f <= g.last) gap = std::max(gap, g.reason == "no_content" ? kGapNoContent : kGapLost);
        for (const AnomalyRecord& x : s.flags) flag |= f >= x.first && f <= x.last;
        for (const FrameSpan& x : s.weak) weak |= f >= x.first && f <= x.last;
        re |= std::count(s.reacquired.begin(), s.reacquired.end(), f) > 0;
        contour |= std::count(s.contours.begin(), s.contours.end(), f) > 0;
      }
      if (key) coverage = kCoverageKeyframe;
      EXPECT_EQ(b.coverage[c], coverage) << "column " << c << " frames " << a << "-" << z;
      EXPECT_EQ(b.gap[c], gap) << "column " << c;
      EXPECT_EQ(b.keyframe[c], key) << "column " << c;
      EXPECT_EQ(b.reacquired[c], re) << "column " << c;
      EXPECT_EQ(b.flag[c], flag) << "column " << c;
      EXPECT_EQ(b.weak[c], weak) << "column " << c;
      EXPECT_EQ(b.contour[c], contour) << "column " << c;
    }
  }
}

TEST(TimelineBins, DrawingThreeHundredThousandFramesIsBoundedByTheWidth) {
  // 300,000 frames with 30,000 keyframes, 1,000 flags: every lane is at most one rectangle per column, however many
  // frames, keyframes or flags there are.
  const Sequence s = MakeSequence(300000, 10, 11);
  const int width = 1200;
  const TimelineBins whole = AggregateTimeline(s.Inputs(), 0, 299999, width);
  size_t shapes = 0;
  for (const auto& lane : {TimelineRuns(whole.coverage), TimelineRuns(whole.gap), TimelineRuns(whole.keyframe),
                           TimelineRuns(whole.reacquired), TimelineRuns(whole.flag), TimelineRuns(whole.weak),
                           TimelineRuns(whole.contour)}) {
    EXPECT_LE(lane.size(), static_cast<size_t>(width));
    shapes += lane.size();
  }
  // Every column of 250 frames holds keyframes: the coverage and the keyframe lane are one run each.
  EXPECT_EQ(TimelineRuns(whole.coverage).size(), 1u);
  EXPECT_EQ(TimelineRuns(whole.keyframe).size(), 1u);
  EXPECT_LE(shapes, 7u * width);
  std::printf("[ timeline ] 300000 frames at %d px: %zu shapes (keyframes %zu, flags %zu)\n", width, shapes,
              s.keyframes.size(), s.flags.size());
  // Zoomed in to 100 frames: keyframes every 10 frames are 10 separate runs.
  const TimelineBins zoomed = AggregateTimeline(s.Inputs(), 150000, 150099, width);
  EXPECT_EQ(TimelineRuns(zoomed.keyframe).size(), 10u);
}

TEST(TimelineBins, RunsMergeEqualColumnsAndSkipZeros) {
  const std::vector<int> codes = {0, 2, 2, 3, 0, 0, 3, 3};
  const std::vector<TimelineRun> runs = TimelineRuns(codes);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].x0, 1);
  EXPECT_EQ(runs[0].x1, 3);
  EXPECT_EQ(runs[0].code, 2);
  EXPECT_EQ(runs[2].x0, 6);
  EXPECT_EQ(runs[2].x1, 8);
}

TEST(TimelineBins, WheelZoomKeepsTheFrameUnderTheCursorAndPanStaysInside) {
  const int64_t n = 300000;
  // Zoom in about frame 120000 of the whole range: it stays at the same fraction of the width.
  auto [f, l] = ZoomTimelineRange(0, n - 1, n, 120000.0, 0.8);
  EXPECT_EQ(l - f + 1, 240000);
  EXPECT_NEAR((120000.0 - f) / (l - f + 1), 120000.0 / n, 1e-4);
  // Many zoom-ins stop at the minimum span; zoom-outs at the whole sequence.
  int64_t a = 0, b = n - 1;
  for (int i = 0; i < 200; ++i) std::tie(a, b) = ZoomTimelineRange(a, b, n, 299990.0, 0.8);
  EXPECT_EQ(b - a + 1, 10);
  EXPECT_LE(b, n - 1);
  for (int i = 0; i < 200; ++i) std::tie(a, b) = ZoomTimelineRange(a, b, n, 5.0, 1.25);
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, n - 1);
  // Panning keeps the span and the range inside the sequence.
  auto [p0, p1] = PanTimelineRange(1000, 1999, n, -5000);
  EXPECT_EQ(p0, 0);
  EXPECT_EQ(p1, 999);
  std::tie(p0, p1) = PanTimelineRange(1000, 1999, n, 10000000);
  EXPECT_EQ(p1, n - 1);
  EXPECT_EQ(p1 - p0, 999);
}

}  // namespace
}  // namespace twinlabel
