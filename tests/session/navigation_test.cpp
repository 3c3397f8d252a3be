// Navigation (session/navigation.h) on a synthetic project, without a window: weak spans are walked both ways and
// named, keyframes likewise, and a direction with nothing in it says so without moving.
#include "session/navigation.h"

#include <gtest/gtest.h>

#include <limits>

#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

// One step as the workstation takes it: moves the session to the target when there is one.
bool Navigate(Session& s, NavTarget target, bool forward, std::string* message) {
  StatusOr<NavigationStep> step = FindNavigationStep(s, target, forward);
  EXPECT_TRUE(step.ok()) << step.status().message();
  if (!step.ok()) return false;
  *message = step->message;
  if (!step->frame) return false;
  s.SetFrame(*step->frame);
  return true;
}

TEST(Navigation, WalksWeakSpansAndKeyframesAndSaysWhenThereIsNone) {
  testing::SynthProject p = testing::MakeSynthProject("ui_navigation", 24, 160, 128, 12);
  // Frames 3-5 bridged by interpolation, 15-16 tracked with a low confidence.
  std::vector<FramePose> weak;
  for (int64_t f : {3, 4, 5, 15, 16}) {
    FramePose fp;
    fp.frame = f;
    fp.cam_from_twin = p.gt.frames[static_cast<size_t>(f)].cam_from_twin;
    fp.source = f < 10 ? PoseSource::kInterpolated : PoseSource::kFused;
    fp.quality.confidence = f < 10 ? std::numeric_limits<double>::quiet_NaN() : 0.2;
    weak.push_back(fp);
  }
  ASSERT_TRUE(p.store->WriteFramePoses(p.sequence.id, weak).ok());
  const std::string path = p.store->path();
  p.store.reset();
  auto opened = Session::Open(path);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  Session& s = **opened;
  std::string flash;
  s.SetFrame(0);

  EXPECT_TRUE(Navigate(s, NavTarget::kWeakSpan, true, &flash));
  EXPECT_EQ(s.frame(), 3);
  EXPECT_NE(flash.find("interpolated frames 3-5"), std::string::npos) << flash;
  EXPECT_TRUE(Navigate(s, NavTarget::kWeakSpan, true, &flash));
  EXPECT_EQ(s.frame(), 15);
  EXPECT_NE(flash.find("low confidence frames 15-16"), std::string::npos) << flash;
  EXPECT_FALSE(Navigate(s, NavTarget::kWeakSpan, true, &flash));
  EXPECT_EQ(s.frame(), 15);
  EXPECT_NE(flash.find("no weak"), std::string::npos) << flash;
  EXPECT_TRUE(Navigate(s, NavTarget::kWeakSpan, false, &flash));
  EXPECT_EQ(s.frame(), 3);

  EXPECT_TRUE(Navigate(s, NavTarget::kKeyframe, true, &flash));  // keyframes at 0 and 12
  EXPECT_EQ(s.frame(), 12);
  EXPECT_FALSE(Navigate(s, NavTarget::kKeyframe, true, &flash));
  EXPECT_EQ(s.frame(), 12);
  EXPECT_FALSE(Navigate(s, NavTarget::kGap, true, &flash));  // the project has no gaps
  EXPECT_NE(flash.find("no tracking gap after"), std::string::npos) << flash;
  EXPECT_FALSE(Navigate(s, NavTarget::kFlag, true, &flash));  // nor flags
  EXPECT_NE(flash.find("no open flags"), std::string::npos) << flash;
  // Suggestions come from the headless ranking; whatever it returns, walking them lands on one of them.
  StatusOr<std::vector<KeyframeSuggestion>> suggestions = s.KeyframeSuggestions();
  ASSERT_TRUE(suggestions.ok()) << suggestions.status().message();
  s.SetFrame(0);
  const bool moved = Navigate(s, NavTarget::kSuggestion, true, &flash);
  EXPECT_EQ(moved, !suggestions->empty() && suggestions->back().frame > 0);
  if (moved) {
    bool on_one = false;
    for (const KeyframeSuggestion& k : *suggestions) on_one |= k.frame == s.frame();
    EXPECT_TRUE(on_one) << "frame " << s.frame();
  }
}

}  // namespace
}  // namespace twinlabel
