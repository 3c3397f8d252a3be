// Weak spans (labelling/pose_spans.h) and the check's one-line summary (labelling/check_summary.h).
#include "labelling/pose_spans.h"

#include <gtest/gtest.h>

#include <limits>

#include "labelling/check_summary.h"

namespace twinlabel {
namespace {

FramePose Pose(int64_t frame, PoseSource source, double confidence) {
  FramePose p;
  p.frame = frame;
  p.source = source;
  p.quality.confidence = confidence;
  return p;
}

TEST(PoseSpans, InterpolatedAndLowConfidenceRunsBreakAtGoodFramesKeyframesAndHoles) {
  std::map<int64_t, FramePose> poses;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int64_t f = 0; f < 40; ++f) poses[f] = Pose(f, PoseSource::kFused, 0.9);
  for (int64_t f = 5; f <= 9; ++f) poses[f] = Pose(f, PoseSource::kInterpolated, nan);
  for (int64_t f = 10; f <= 11; ++f) poses[f] = Pose(f, PoseSource::kFused, 0.2);  // joins the span before
  for (int64_t f = 20; f <= 25; ++f) poses[f] = Pose(f, PoseSource::kFused, 0.3);
  poses.erase(30);
  poses[29] = Pose(29, PoseSource::kInterpolated, nan);
  poses[31] = Pose(31, PoseSource::kInterpolated, nan);
  poses[35] = Pose(35, PoseSource::kFused, nan);  // not measured: not weak
  std::map<int64_t, KeyframeRecord> keys;
  keys[22] = KeyframeRecord();  // a keyframe splits the low-confidence run
  const std::vector<FrameSpan> spans = WeakPoseSpans(poses, keys);
  ASSERT_EQ(spans.size(), 5u);
  EXPECT_EQ(spans[0].first, 5);
  EXPECT_EQ(spans[0].last, 11);
  EXPECT_EQ(spans[0].reason, "interpolated, low confidence");
  EXPECT_EQ(spans[1].first, 20);
  EXPECT_EQ(spans[1].last, 21);
  EXPECT_EQ(spans[1].reason, "low confidence");
  EXPECT_EQ(spans[2].first, 23);
  EXPECT_EQ(spans[2].last, 25);
  EXPECT_EQ(spans[3].first, 29);  // frame 30 has no pose: two spans
  EXPECT_EQ(spans[3].last, 29);
  EXPECT_EQ(spans[3].reason, "interpolated");
  EXPECT_EQ(spans[4].first, 31);

  EXPECT_EQ(NextSpan(spans, 0, true)->first, 5);
  EXPECT_EQ(NextSpan(spans, 5, true)->first, 20);
  EXPECT_EQ(NextSpan(spans, 7, false)->first, 5);  // from inside a span: its start
  EXPECT_EQ(NextSpan(spans, 5, false), std::nullopt);
  EXPECT_EQ(NextSpan(spans, 31, true), std::nullopt);
  EXPECT_EQ(NextSpan(spans, 100, false)->first, 31);
  WeakSpanOptions strict;
  strict.min_confidence = 0.95;  // now every measured fused frame is weak too
  EXPECT_LT(WeakPoseSpans(poses, keys, strict).size(), spans.size());
}

TEST(CheckSummary, SaysNoFlagsAndCountsWhatItFound) {
  AnomalyCheckResult none;
  none.frames_checked = 300;
  EXPECT_EQ(SummarizeAnomalyCheck(none), "checked 300 frames: no flags");
  AnomalyCheckResult some;
  some.frames_checked = 1;
  AnomalyRecord a;
  a.type = "abrupt_translation";
  some.open = {a, a};
  some.reopened = {a};
  some.reviewed_kept = 1;
  const std::string text = SummarizeAnomalyCheck(some);
  EXPECT_NE(text.find("checked 1 frame:"), std::string::npos) << text;
  EXPECT_NE(text.find("2 new open flags (2 "), std::string::npos) << text;
  EXPECT_NE(text.find("1 re-opened"), std::string::npos) << text;
  EXPECT_NE(text.find("1 review stands"), std::string::npos) << text;
  EXPECT_EQ(text.find("no flags"), std::string::npos) << text;
}

}  // namespace
}  // namespace twinlabel
