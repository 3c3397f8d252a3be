#include "labelling/keyframe_suggestions.h"

#include <gtest/gtest.h>

namespace twinlabel {
namespace {

std::vector<PoseSample> Track(int64_t n, const std::vector<int64_t>& keyframes) {
  std::vector<PoseSample> out;
  for (int64_t f = 0; f < n; ++f) {
    PoseSample s;
    s.frame = f;
    s.t = Eigen::Vector3d(0, 0, 200);
    s.is_keyframe = std::find(keyframes.begin(), keyframes.end(), f) != keyframes.end();
    s.is_tracked = !s.is_keyframe;
    s.inliers = 100;
    s.reprojection_px = 0.5;
    s.visible_fraction = 0.9;
    out.push_back(s);
  }
  return out;
}

TEST(KeyframeSuggestions, NoKeyframesSuggestsTheMiddle) {
  const auto s = SuggestKeyframes({}, 1000);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].frame, 500);
  EXPECT_EQ(s[0].reason, "unlabelled");
}

TEST(KeyframeSuggestions, LongestIntervalFirstThenWeakFrames) {
  auto samples = Track(2000, {0, 400, 1600, 1999});
  samples[300].inliers = 3;  // weak tracking near frame 300
  const auto s = SuggestKeyframes(samples, 2000);
  ASSERT_GE(s.size(), 3u);
  EXPECT_EQ(s[0].frame, 1000);  // middle of the 1200-frame interval
  EXPECT_EQ(s[0].reason, "long_interval");
  EXPECT_EQ(s[1].frame, 300);   // 12 / 3 = 4 beats 400/300
  EXPECT_EQ(s[1].reason, "low_confidence");
  for (const auto& x : s)
    for (int64_t k : {0, 400, 1600, 1999}) EXPECT_GE(std::llabs(x.frame - k), 30);
}

TEST(KeyframeSuggestions, DisagreementRanksByMagnitudeAndKeepsSpacing) {
  auto samples = Track(600, {0, 299, 599});
  for (int64_t f = 100; f < 110; ++f) {
    samples[f].forward_R = samples[f].backward_R = samples[f].R;
    samples[f].forward_t = samples[f].t;
    samples[f].backward_t = samples[f].t + Eigen::Vector3d(0, 0, 2.0 + f - 100);
  }
  SuggestionOptions options;
  options.max_suggestions = 5;
  const auto s = SuggestKeyframes(samples, 600, options);
  ASSERT_EQ(s.size(), 1u);  // all ten frames are within 30 of the best one
  EXPECT_EQ(s[0].frame, 109);
  EXPECT_EQ(s[0].reason, "track_disagreement");
}

}  // namespace
}  // namespace twinlabel
