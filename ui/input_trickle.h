#pragma once
// Frame-by-frame delivery of queued input events, so that no press is lost when frames are slow.
//
// ImGui 1.86 reads key and mouse state once per frame. When a software-rendered frame takes 100 ms, a key press and
// its release (or a click and the motion after it) land in the same frame and the press is never seen. The window's
// events are therefore queued as they arrive, and each frame takes events from the front of the queue only until
// one would undo or blur a change already made in that frame: the second change of a key or button, a key or motion
// after a button change, a button change after motion, a key release after a key press. The rest waits for the next frame. Ordinary motion and typing still arrive together.
#include <deque>
#include <vector>

namespace twinlabel::ui {

struct InputEvent {
  enum class Kind { kKey, kChar, kMouseButton, kMousePos, kScroll, kFocus, kCursorEnter };
  Kind kind = Kind::kKey;
  int code = 0;     // key (GLFW key code), mouse button, or the character for kChar
  int scancode = 0;
  int action = 0;   // GLFW_PRESS (1), GLFW_RELEASE (0) or GLFW_REPEAT (2); focused/entered as 0/1
  int mods = 0;
  double x = 0, y = 0;  // cursor position or scroll offsets
};

// Removes from the front of `pending` the events that one frame may see, in order; at least one when any is queued.
std::vector<InputEvent> TakeFrameEvents(std::deque<InputEvent>& pending);

}  // namespace twinlabel::ui
