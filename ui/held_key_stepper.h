#pragma once
// Frame stepping while an arrow key is held: one step at the press, then a steady rate after a short delay,
// counted from the clock and not from UI frames, so a slow frame (software GL, a decode) takes several steps at once
// instead of slowing the stepping down. No ImGui here, so that tests drive it with made-up times.
#include <cstdint>

namespace twinlabel::ui {

struct HeldKeyStepOptions {
  // Seconds the key must stay down before repeating starts (a tap steps exactly once).
  double delay_s = 0.25;
  // Steps per second once repeating (frames per second of stepping).
  double rate_hz = 15.0;
  // After a stall (a UI frame longer than this, in seconds), the steps it would owe beyond this much time are
  // dropped, so a freeze never ends in a jump of many frames.
  double max_catch_up_s = 0.25;
  bool Check() const;
};

// Turns (key down?, time) samples into steps. Feed it once per UI frame; a sample with the key up resets it.
class HeldKeyStepper {
 public:
  explicit HeldKeyStepper(const HeldKeyStepOptions& options = {}) : options_(options) {}

  // Steps to take now (0 or more) for the key's state at `now_s` (seconds, any monotonic clock).
  int Update(bool down, double now_s);

  void set_options(const HeldKeyStepOptions& options) { options_ = options; }
  const HeldKeyStepOptions& options() const { return options_; }
  bool held() const { return held_; }

 private:
  // Steps due from the press at `press_s_` up to `now_s` (the press itself counts as one).
  int64_t StepsDue(double now_s) const;

  HeldKeyStepOptions options_;
  bool held_ = false;
  double press_s_ = 0;
  int64_t emitted_ = 0;
  double last_s_ = 0;
};

}  // namespace twinlabel::ui
