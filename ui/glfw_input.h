#pragma once
// The window's input, queued and handed to ImGui a frame's worth at a time (see ui/input_trickle.h).
//
// Use: Install() after ImGui_ImplGlfw_InitForOpenGL(window, /*install_callbacks=*/false); each frame
// glfwPollEvents(), then DeliverFrame() before ImGui_ImplGlfw_NewFrame() and ApplyMouse() after it (the 1.86 backend
// polls the mouse there; ApplyMouse replaces that with the queued state).
#include <cstddef>
#include <deque>

#include "ui/input_trickle.h"

struct GLFWwindow;

namespace twinlabel::ui {

class GlfwInput {
 public:
  // One window at a time; the GLFW callbacks find the queue through a static pointer.
  void Install(GLFWwindow* window);
  void Uninstall();
  void DeliverFrame();
  void ApplyMouse() const;
  size_t pending() const { return pending_.size(); }
  // Queues an event as if the window had sent it (scripted input, ui/input_script.h).
  void Inject(const InputEvent& e) { Push(e); }
  // Scripted runs: the window's own events are dropped, so only the script drives the workstation. On a display
  // shared with other windows (GUI tests run side by side under one Xvfb) the pointer leaves and enters the window
  // as they open and close, which would move the scripted cursor out of the window.
  void IgnoreWindowEvents(bool ignore) { ignore_window_events_ = ignore; }

 private:
  static GlfwInput* active_;
  static void OnKey(GLFWwindow* w, int key, int scancode, int action, int mods);
  static void OnChar(GLFWwindow* w, unsigned int c);
  static void OnMouseButton(GLFWwindow* w, int button, int action, int mods);
  static void OnCursorPos(GLFWwindow* w, double x, double y);
  static void OnScroll(GLFWwindow* w, double dx, double dy);
  static void OnFocus(GLFWwindow* w, int focused);
  static void OnCursorEnter(GLFWwindow* w, int entered);
  void Push(const InputEvent& e) { pending_.push_back(e); }
  static GlfwInput* Listening() { return active_ && !active_->ignore_window_events_ ? active_ : nullptr; }

  GLFWwindow* window_ = nullptr;
  std::deque<InputEvent> pending_;
  bool buttons_[5] = {false, false, false, false, false};
  bool inside_ = false;
  bool have_pos_ = false;
  bool ignore_window_events_ = false;
  double x_ = 0, y_ = 0;
};

}  // namespace twinlabel::ui
