#include "ui/input_trickle.h"

#include <set>

namespace twinlabel::ui {

std::vector<InputEvent> TakeFrameEvents(std::deque<InputEvent>& pending) {
  std::vector<InputEvent> frame;
  std::set<int> keys_changed;
  std::set<int> buttons_changed;
  bool typed = false;
  bool moved = false;
  bool key_pressed = false;
  while (!pending.empty()) {
    const InputEvent& e = pending.front();
    bool defer = false;
    switch (e.kind) {
      case InputEvent::Kind::kKey:
        // A repeat changes nothing ImGui 1.86 can see (it has no key-repeat events of its own), so it never defers.
        // A release after another key's press waits: the pressed key must be seen with the keys held with it
        // (xdotool's shift+Right releases Shift before Right).
        if (e.action != 2)
          defer = keys_changed.count(e.code) > 0 || !buttons_changed.empty() || typed || (e.action == 0 && key_pressed);
        break;
      case InputEvent::Kind::kChar:
        defer = !buttons_changed.empty();
        break;
      case InputEvent::Kind::kMouseButton:
        // A press or release after motion waits a frame: widgets see the cursor over them before the press (1.86
        // tabs select on a press only when hovered in an earlier frame), and a drag sees its last motion before
        // the release ends it.
        defer = buttons_changed.count(e.code) > 0 || moved;
        break;
      case InputEvent::Kind::kMousePos:
        // Motion after a press or release would move the click (ImGui sees one position per frame).
        defer = !buttons_changed.empty();
        break;
      case InputEvent::Kind::kScroll:
      case InputEvent::Kind::kFocus:
      case InputEvent::Kind::kCursorEnter:
        break;
    }
    if (defer && !frame.empty()) break;
    if (e.kind == InputEvent::Kind::kKey && e.action != 2) keys_changed.insert(e.code);
    if (e.kind == InputEvent::Kind::kKey && e.action == 1) key_pressed = true;
    if (e.kind == InputEvent::Kind::kMouseButton) buttons_changed.insert(e.code);
    if (e.kind == InputEvent::Kind::kChar) typed = true;
    if (e.kind == InputEvent::Kind::kMousePos) moved = true;
    frame.push_back(e);
    pending.pop_front();
  }
  return frame;
}

}  // namespace twinlabel::ui
