#include "ui/held_key_stepper.h"

#include <algorithm>
#include <cmath>

namespace twinlabel::ui {

bool HeldKeyStepOptions::Check() const {
  return std::isfinite(delay_s) && delay_s >= 0 && std::isfinite(rate_hz) && rate_hz > 0 && rate_hz <= 1000 &&
         std::isfinite(max_catch_up_s) && max_catch_up_s > 0;
}

int64_t HeldKeyStepper::StepsDue(double now_s) const {
  const double repeating_s = now_s - press_s_ - options_.delay_s;
  if (repeating_s < 0) return 1;
  // Repeat k (k >= 1) falls at press + delay + (k - 1) / rate; a tiny slack keeps exact multiples on their step.
  return 2 + static_cast<int64_t>(std::floor(repeating_s * options_.rate_hz + 1e-9));
}

int HeldKeyStepper::Update(bool down, double now_s) {
  if (!down) {
    held_ = false;
    return 0;
  }
  if (!held_) {
    held_ = true;
    press_s_ = now_s;
    last_s_ = now_s;
    emitted_ = 1;
    return 1;
  }
  // A stall longer than the catch-up window: forget the steps owed before the window's start.
  if (now_s - last_s_ > options_.max_catch_up_s) {
    const double window_start = now_s - options_.max_catch_up_s;
    emitted_ = std::max(emitted_, StepsDue(window_start));
  }
  last_s_ = now_s;
  const int64_t due = StepsDue(now_s);
  const int64_t steps = std::max<int64_t>(0, due - emitted_);
  emitted_ = std::max(emitted_, due);
  return static_cast<int>(steps);
}

}  // namespace twinlabel::ui
