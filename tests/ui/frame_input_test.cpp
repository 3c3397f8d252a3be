// The go-to field (ui/frame_input.h): frame indices, seconds and m:ss.mmm times as the timeline prints them.
#include "ui/frame_input.h"

#include <gtest/gtest.h>

#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

TEST(FrameInput, ReadsFramesSecondsAndTimes) {
  const double fps = 30;
  const int64_t n = 300;
  EXPECT_EQ(ParseFrameInput("0", fps, n)->frame, 0);
  EXPECT_EQ(ParseFrameInput(" 123 ", fps, n)->frame, 123);
  EXPECT_EQ(ParseFrameInput("2.5s", fps, n)->frame, 75);
  EXPECT_EQ(ParseFrameInput("0:02.500", fps, n)->frame, 75);
  EXPECT_EQ(ParseFrameInput("0:0:9", fps, n)->frame, 270);
  // The time the timeline shows for a frame leads back to that frame.
  for (int64_t f : {0, 1, 29, 30, 157, 299}) {
    auto back = ParseFrameInput(FormatTime(f / fps), fps, n);
    ASSERT_TRUE(back) << FormatTime(f / fps);
    EXPECT_EQ(back->frame, f) << FormatTime(f / fps);
    EXPECT_FALSE(back->clamped);
  }
}

TEST(FrameInput, ClampsPastTheEndAndRefusesWhatIsNoFrame) {
  auto past = ParseFrameInput("1000", 30, 300);
  ASSERT_TRUE(past);
  EXPECT_EQ(past->frame, 299);
  EXPECT_TRUE(past->clamped);
  EXPECT_TRUE(ParseFrameInput("1:00", 30, 300)->clamped);
  for (const char* bad : {"", "  ", "-3", "12.5", "abc", "1:2:3:4", "1.5:00", "s", "3x"})
    EXPECT_FALSE(ParseFrameInput(bad, 30, 300)) << bad;
  EXPECT_FALSE(ParseFrameInput("3", 30, 0));  // an empty sequence
}

TEST(FrameNumbering, TheStatusBarAndTimelineSayTheLastIndex) {
  EXPECT_EQ(FormatFrameOf(0, 300), "0 / 299");
  EXPECT_EQ(FormatFrameOf(299, 300), "299 / 299");
  EXPECT_EQ(FormatFrameOf(0, 0), "0 / 0");
}

}  // namespace
}  // namespace twinlabel::ui
