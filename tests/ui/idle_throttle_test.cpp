// The idle frame cap (ui/idle_throttle.h): full rate while anything is active and for quiet_s after it, then at most
// idle_fps frames a second, and full rate again on the first active frame.
#include "ui/idle_throttle.h"

#include <gtest/gtest.h>

namespace twinlabel::ui {
namespace {

// Simulates a loop whose frames take `frame_s` to draw, waiting as told; returns the frames drawn in [from, to).
int FramesIn(IdleThrottle& t, double* now, double to, double frame_s, bool active) {
  int frames = 0;
  while (*now < to) {
    *now += t.Wait(*now, active);
    *now += frame_s;
    ++frames;
  }
  return frames;
}

TEST(IdleThrottle, FullRateWhileActiveThenCappedThenFullAgain) {
  IdleThrottle t({1.0, 20});
  double now = 0;
  const double frame_s = 1.0 / 200;  // a cheap frame: uncapped, 200 fps
  EXPECT_NEAR(FramesIn(t, &now, 2.0, frame_s, true), 400, 2);  // active: never waits
  EXPECT_FALSE(t.idle(now));
  // Quiet: the first second still runs at full rate, then about 20 frames a second.
  EXPECT_NEAR(FramesIn(t, &now, 3.0, frame_s, false), 200, 2);
  const int capped = FramesIn(t, &now, 5.0, frame_s, false);
  EXPECT_GE(capped, 38);
  EXPECT_LE(capped, 42);
  EXPECT_TRUE(t.idle(now));
  // The first active frame does not wait, nor do the ones after it.
  EXPECT_EQ(t.Wait(now, true), 0.0);
  EXPECT_NEAR(FramesIn(t, &now, now + 1.0, frame_s, true), 200, 2);
}

TEST(IdleThrottle, ASlowFrameIsNotDelayedFurtherAndZeroFpsNeverCaps) {
  IdleThrottle t({0.5, 20});
  double now = 0;
  FramesIn(t, &now, 1.0, 0.01, false);
  // Idle: a quick frame is followed by a wait for the rest of the period (0.05 s) ...
  const double w = t.Wait(now, false);
  EXPECT_NEAR(w, 0.04, 1e-9);
  now += w + 0.08;  // ... but a frame that took longer than the period is followed at once.
  EXPECT_EQ(t.Wait(now, false), 0.0);
  IdleThrottle never({0.5, 0});
  double n = 0;
  EXPECT_NEAR(FramesIn(never, &n, 3.0, 0.01, false), 300, 2);
}

}  // namespace
}  // namespace twinlabel::ui
