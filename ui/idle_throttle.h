#pragma once
// The workstation's frame pacing when nobody is using it: after `quiet_s` without input (no event queued, no key or
// mouse button held) and without playback or scripted input, frames are capped at `idle_fps` by waiting for events
// with a time-out instead of polling. Any input wakes the loop at once, so interaction runs at full rate; progress
// bars, finished tasks and decoded frames still show within 1 / idle_fps. A redraw of an unchanged picture at 75
// fps costs a core on the 2-core machines the labellers share with their background tracking jobs.
namespace twinlabel::ui {

struct IdleThrottleOptions {
  double quiet_s = 1.0;  // this long without activity before frames are capped
  double idle_fps = 20;  // the cap (0 = never cap)
};

class IdleThrottle {
 public:
  explicit IdleThrottle(IdleThrottleOptions options = {}) : options_(options) {}
  // Called once a frame at time now_s (seconds, any steady clock) with whether anything active happened this
  // frame (input, playback, a script, a measurement of the frame rate). Returns how long the loop may wait for
  // events before its next frame (0 = poll and draw at once).
  double Wait(double now_s, bool active) {
    if (active || last_active_s_ < 0) last_active_s_ = now_s;
    const double since_frame = last_frame_s_ < 0 ? 1e9 : now_s - last_frame_s_;
    double wait = 0.0;
    if (options_.idle_fps > 0 && now_s - last_active_s_ >= options_.quiet_s) {
      const double period = 1.0 / options_.idle_fps;
      wait = since_frame >= period ? 0.0 : period - since_frame;
    }
    last_frame_s_ = now_s + wait;  // when this frame starts at the latest (an event may wake it earlier)
    return wait;
  }
  // Whether the last call found the loop idle (for the status bar's frame-rate reading).
  bool idle(double now_s) const { return last_active_s_ >= 0 && now_s - last_active_s_ >= options_.quiet_s; }

 private:
  IdleThrottleOptions options_;
  double last_active_s_ = -1;
  double last_frame_s_ = -1;
};

}  // namespace twinlabel::ui
