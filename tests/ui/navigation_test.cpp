// Navigation (ui/navigation.h) on a synthetic project, without a window: weak spans are walked both ways and named in
// the flash line, keyframes likewise, and a direction with nothing in it says so without moving.
#include "ui/navigation.h"

#include <gtest/gtest.h>

#include <limits>

#include "tests/labelling/export_fixture.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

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
  AppState app;  // no window and no renderer: navigation needs only the session
  auto opened = Session::Open(path);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  app.session = std::move(opened).value();
  Session& s = *app.session;
  s.SetFrame(0);

  EXPECT_TRUE(Navigate(app, NavTarget::kWeakSpan, true));
  EXPECT_EQ(s.frame(), 3);
  EXPECT_NE(app.flash.find("interpolated frames 3-5"), std::string::npos) << app.flash;
  EXPECT_TRUE(Navigate(app, NavTarget::kWeakSpan, true));
  EXPECT_EQ(s.frame(), 15);
  EXPECT_NE(app.flash.find("low confidence frames 15-16"), std::string::npos) << app.flash;
  EXPECT_FALSE(Navigate(app, NavTarget::kWeakSpan, true));
  EXPECT_EQ(s.frame(), 15);
  EXPECT_NE(app.flash.find("no weak"), std::string::npos) << app.flash;
  EXPECT_TRUE(Navigate(app, NavTarget::kWeakSpan, false));
  EXPECT_EQ(s.frame(), 3);

  EXPECT_TRUE(Navigate(app, NavTarget::kKeyframe, true));  // keyframes at 0 and 12
  EXPECT_EQ(s.frame(), 12);
  EXPECT_FALSE(Navigate(app, NavTarget::kKeyframe, true));
  EXPECT_EQ(s.frame(), 12);
  EXPECT_FALSE(Navigate(app, NavTarget::kGap, true));  // the project has no gaps
  EXPECT_NE(app.flash.find("no tracking gap after"), std::string::npos) << app.flash;
  EXPECT_FALSE(Navigate(app, NavTarget::kFlag, true));  // nor flags
  EXPECT_NE(app.flash.find("no open flags"), std::string::npos) << app.flash;
  // Suggestions come from the headless ranking; whatever it returns, walking them lands on one of them.
  StatusOr<std::vector<KeyframeSuggestion>> suggestions = s.KeyframeSuggestions();
  ASSERT_TRUE(suggestions.ok()) << suggestions.status().message();
  s.SetFrame(0);
  const bool moved = Navigate(app, NavTarget::kSuggestion, true);
  EXPECT_EQ(moved, !suggestions->empty() && suggestions->back().frame > 0);
  if (moved) {
    bool on_one = false;
    for (const KeyframeSuggestion& k : *suggestions) on_one |= k.frame == s.frame();
    EXPECT_TRUE(on_one) << "frame " << s.frame();
  }
}

}  // namespace
}  // namespace twinlabel::ui
