#include "ui/glfw_input.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <imgui.h>

#include <cfloat>

namespace twinlabel::ui {

GlfwInput* GlfwInput::active_ = nullptr;

void GlfwInput::Install(GLFWwindow* window) {
  window_ = window;
  active_ = this;
  glfwSetKeyCallback(window, OnKey);
  glfwSetCharCallback(window, OnChar);
  glfwSetMouseButtonCallback(window, OnMouseButton);
  glfwSetCursorPosCallback(window, OnCursorPos);
  glfwSetScrollCallback(window, OnScroll);
  glfwSetWindowFocusCallback(window, OnFocus);
  glfwSetCursorEnterCallback(window, OnCursorEnter);
  // The cursor may already be over the window: no enter event will come for that.
  inside_ = glfwGetWindowAttrib(window, GLFW_HOVERED) != 0;
  glfwGetCursorPos(window, &x_, &y_);
  have_pos_ = inside_;
}

void GlfwInput::Uninstall() {
  if (!window_) return;
  glfwSetKeyCallback(window_, nullptr);
  glfwSetCharCallback(window_, nullptr);
  glfwSetMouseButtonCallback(window_, nullptr);
  glfwSetCursorPosCallback(window_, nullptr);
  glfwSetScrollCallback(window_, nullptr);
  glfwSetWindowFocusCallback(window_, nullptr);
  glfwSetCursorEnterCallback(window_, nullptr);
  if (active_ == this) active_ = nullptr;
  window_ = nullptr;
}

void GlfwInput::OnKey(GLFWwindow*, int key, int scancode, int action, int mods) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kKey, key, scancode, action, mods});
}
void GlfwInput::OnChar(GLFWwindow*, unsigned int c) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kChar, static_cast<int>(c)});
}
void GlfwInput::OnMouseButton(GLFWwindow*, int button, int action, int mods) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kMouseButton, button, 0, action, mods});
}
void GlfwInput::OnCursorPos(GLFWwindow*, double x, double y) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kMousePos, 0, 0, 0, 0, x, y});
}
void GlfwInput::OnScroll(GLFWwindow*, double dx, double dy) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kScroll, 0, 0, 0, 0, dx, dy});
}
void GlfwInput::OnFocus(GLFWwindow*, int focused) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kFocus, 0, 0, focused});
}
void GlfwInput::OnCursorEnter(GLFWwindow*, int entered) {
  if (GlfwInput* in = Listening()) in->Push({InputEvent::Kind::kCursorEnter, 0, 0, entered});
}

void GlfwInput::DeliverFrame() {
  for (const InputEvent& e : TakeFrameEvents(pending_)) {
    switch (e.kind) {
      case InputEvent::Kind::kKey:
        ImGui_ImplGlfw_KeyCallback(window_, e.code, e.scancode, e.action, e.mods);
        break;
      case InputEvent::Kind::kChar:
        ImGui_ImplGlfw_CharCallback(window_, static_cast<unsigned int>(e.code));
        break;
      case InputEvent::Kind::kMouseButton:
        if (e.code >= 0 && e.code < 5) buttons_[e.code] = e.action == GLFW_PRESS;
        break;
      case InputEvent::Kind::kMousePos:
        x_ = e.x;
        y_ = e.y;
        have_pos_ = true;
        inside_ = true;
        break;
      case InputEvent::Kind::kScroll:
        ImGui_ImplGlfw_ScrollCallback(window_, e.x, e.y);
        break;
      case InputEvent::Kind::kFocus:
        ImGui_ImplGlfw_WindowFocusCallback(window_, e.action);
        break;
      case InputEvent::Kind::kCursorEnter:
        inside_ = e.action != 0;
        ImGui_ImplGlfw_CursorEnterCallback(window_, e.action);
        break;
    }
  }
}

void GlfwInput::ApplyMouse() const {
  ImGuiIO& io = ImGui::GetIO();
  bool held = false;
  for (int i = 0; i < 5; ++i) {
    io.MouseDown[i] = buttons_[i];
    held = held || buttons_[i];
  }
  // A drag that leaves the window keeps its position (X grabs the pointer while a button is held).
  if (have_pos_ && (inside_ || held)) io.MousePos = ImVec2(static_cast<float>(x_), static_cast<float>(y_));
  else io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
}

}  // namespace twinlabel::ui
