#include "ui/held_key_stepper.h"

#include <gtest/gtest.h>

namespace twinlabel::ui {
namespace {

// Steps taken while a key is held from t = 0 to `hold_s`, sampled every `frame_s` (a UI running at 1 / frame_s
// fps), the last sample exactly at `hold_s`, then released.
int StepsOverHold(const HeldKeyStepOptions& options, double hold_s, double frame_s) {
  HeldKeyStepper stepper(options);
  int steps = 0;
  double t = 0;
  for (; t < hold_s; t += frame_s) steps += stepper.Update(true, t);
  steps += stepper.Update(true, hold_s);
  steps += stepper.Update(false, hold_s + frame_s);
  return steps;
}

TEST(HeldKeyStepperTest, ATapStepsOnce) {
  HeldKeyStepper stepper;
  EXPECT_EQ(stepper.Update(true, 10.0), 1);
  EXPECT_EQ(stepper.Update(true, 10.1), 0);
  EXPECT_EQ(stepper.Update(true, 10.2), 0);
  EXPECT_EQ(stepper.Update(false, 10.24), 0);
  EXPECT_FALSE(stepper.held());
  EXPECT_EQ(stepper.Update(false, 11.0), 0);
}

TEST(HeldKeyStepperTest, HeldKeyStepsAtTheRateWhateverTheUiFrameRate) {
  HeldKeyStepOptions options;
  options.delay_s = 0.25;
  options.rate_hz = 15.0;
  // 1 at the press, 1 when the delay ends (0.25 s), then one every 1/15 s up to 1.25 s: 15 more.
  const int expected = 17;
  EXPECT_EQ(StepsOverHold(options, 1.25, 1.0 / 144), expected);
  EXPECT_EQ(StepsOverHold(options, 1.25, 1.0 / 60), expected);
  EXPECT_EQ(StepsOverHold(options, 1.25, 1.0 / 8), expected);  // a slow software-GL frame: several steps at once
  // A 0.3 s hold (the "two steps") gives the press, the first repeat, nothing more yet.
  EXPECT_EQ(StepsOverHold(options, 0.3, 1.0 / 60), 2);
}

TEST(HeldKeyStepperTest, RateAndDelayAreSettings) {
  HeldKeyStepOptions fast;
  fast.delay_s = 0.0;
  fast.rate_hz = 30.0;
  // No delay: the press, then a repeat every 1/30 s from t = 0 (its first repeat falls at the press too).
  EXPECT_EQ(StepsOverHold(fast, 1.0, 1.0 / 60), 1 + 31);
  HeldKeyStepOptions slow;
  slow.delay_s = 0.5;
  slow.rate_hz = 4.0;
  EXPECT_EQ(StepsOverHold(slow, 1.0, 1.0 / 60), 1 + 3);  // repeats at 0.5, 0.75, 1.0
  EXPECT_TRUE(fast.Check());
  HeldKeyStepOptions bad;
  bad.rate_hz = 0;
  EXPECT_FALSE(bad.Check());
  bad = HeldKeyStepOptions();
  bad.delay_s = -1;
  EXPECT_FALSE(bad.Check());
}

TEST(HeldKeyStepperTest, AStallDoesNotEndInAJump) {
  HeldKeyStepOptions options;
  options.delay_s = 0.25;
  options.rate_hz = 20.0;
  options.max_catch_up_s = 0.25;
  HeldKeyStepper stepper(options);
  EXPECT_EQ(stepper.Update(true, 0.0), 1);
  EXPECT_EQ(stepper.Update(true, 0.2), 0);
  EXPECT_EQ(stepper.Update(true, 0.4), 4);  // repeats at 0.25, 0.30, 0.35, 0.40
  // A 3 s freeze owes 60 steps; only the last 0.25 s of them (5) are taken.
  EXPECT_EQ(stepper.Update(true, 3.4), 5);
  EXPECT_EQ(stepper.Update(true, 3.45), 1);
}

TEST(HeldKeyStepperTest, ReleaseAndPressAgainStartsOver) {
  HeldKeyStepper stepper;
  EXPECT_EQ(stepper.Update(true, 0.0), 1);
  EXPECT_GT(stepper.Update(true, 1.0), 0);
  EXPECT_EQ(stepper.Update(false, 1.01), 0);
  EXPECT_EQ(stepper.Update(true, 1.02), 1);
  EXPECT_EQ(stepper.Update(true, 1.2), 0);  // within the delay again
}

}  // namespace
}  // namespace twinlabel::ui
