// Ctrl+G: a small window with one field, a 0-based frame index or a time (ui/frame_input.h); Enter goes there and
// closes it, Esc closes it.
#include <imgui.h>

#include <algorithm>

#include "ui/frame_input.h"
#include "ui/panels.h"

namespace twinlabel::ui {

void DrawGotoFrameWindow(AppState& app) {
  static char text[64] = "";
  static bool focus = false;
  static std::string error;
  if (!app.show_goto || !app.session) {
    focus = true;  // the next time it opens
    return;
  }
  Session& s = *app.session;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.3f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (!ImGui::Begin("Go to frame or time", &app.show_goto,
                    ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::End();
    return;
  }
  ImGui::Text("frame 0 - %lld, or a time up to %s (m:ss.mmm, or 12.5s)",
              static_cast<long long>(std::max<int64_t>(s.frame_count() - 1, 0)),
              FormatTime((s.frame_count() - 1) / s.fps()).c_str());
  if (focus) {
    ImGui::SetKeyboardFocusHere();
    focus = false;
  }
  ImGui::SetNextItemWidth(220);
  const bool enter = ImGui::InputText("##goto", text, sizeof text, ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if (enter || ImGui::Button("Go")) {
    if (std::optional<FrameInput> in = ParseFrameInput(text, s.fps(), s.frame_count())) {
      GoToFrame(app, in->frame);
      app.Flash("frame " + FormatFrameOf(in->frame, s.frame_count()) + (in->clamped ? " (the last frame)" : ""));
      error.clear();
      text[0] = '\0';
      app.show_goto = false;
    } else {
      error = std::string("not a frame or a time: \"") + text + "\"";
      focus = true;
    }
  }
  if (!error.empty()) ImGui::TextColored(ImVec4(1, 0.45f, 0.45f, 1), "%s", error.c_str());
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) app.show_goto = false;
  ImGui::End();
}

}  // namespace twinlabel::ui
