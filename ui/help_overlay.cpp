// The '?' help overlay listing every shortcut.
#include <imgui.h>

#include "ui/panels.h"

namespace twinlabel::ui {

void DrawHelpOverlay(AppState& app) {
  if (!app.show_help) return;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Always, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(560, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.94f);
  if (!ImGui::Begin("Shortcuts (? to close)", &app.show_help,
                    ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::End();
    return;
  }
  static const char* kRows[][2] = {
      {"Space", "play / pause at the video rate"},
      {"Left / Right", "step -1 / +1 frame; held: 15 frames/s after 0.25 s (gui --step-rate, --step-delay)"},
      {"Shift+Left / Shift+Right", "step -10 / +10 frames"},
      {"Home / End", "first / last frame"},
      {"Ctrl+G", "go to a frame (0-based index) or a time (m:ss.mmm, or 12.5s)"},
      {"PageUp / PageDown", "previous / next keyframe"},
      {"S / Shift+S", "next / previous keyframe suggestion (where a keyframe would help most)"},
      {"W / Shift+W", "next / previous weak span (interpolated, or confidence under 0.5)"},
      {"N / Shift+N", "next / previous open anomaly flag (Review section)"},
      {"G / Shift+G", "next / previous tracking gap (frames left without a pose)"},
      {"K", "toggle a keyframe at this frame with the current pose"},
      {"Ctrl+T", "track the sequence in the background (Project > Jobs)"},
      {"Ctrl+Z / Ctrl+Shift+Z", "undo / redo (a whole drag is one step)"},
      {"F", "fit the image in the viewport"},
      {"1 - 9", "show / hide structure 1 - 9"},
      {"Ctrl+S", "save (every edit is already stored): shows \"saved\""},
      {"Ctrl+O", "open / create a project"},
      {"L", "landmark mode on / off"},
      {"C", "draw an observed contour (click / drag points, Enter stores, Esc cancels; Delete removes a vertex or the selected contour in Align > Contours)"},
      {"? / F1", "this help (Esc closes the help windows)"},
      {"Ctrl+Q", "quit"},
      {"Shift+F / Num .", "fit twin: all visible structures centred at half the image, rotation kept"},
      {"Shift+1 - 6", "view anterior, posterior, lateral, medial, superior, inferior (then fit)"},
      {"Num1 / Num3 / Num7", "anterior / lateral / superior view; with Ctrl the opposite side"},
      {"Left drag", "rotate the twin about the point under the cursor (a drag across the twin: ~180 deg)"},
      {"Ctrl+left drag", "roll the twin like a dial about its centroid (follows the cursor's angle around it)"},
      {"Right drag", "move the twin in the image plane (grabbed point follows)"},
      {"Wheel", "move the twin along the viewing ray"},
      {"Shift / Ctrl while aligning", "fine (x0.1) / coarse (x10; not for rotation: Ctrl rolls)"},
      {"Alt+Wheel / middle drag", "zoom / pan the view"},
      {"Alt+arrows, Alt+PgUp/PgDn", "nudge x / y, z by 1 mm"},
      {"Alt+W/S, Alt+A/D, Alt+Q/E", "nudge rotation about x, y, z by 1 degree"},
  };
  if (ImGui::BeginTable("##keys", 2, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
    for (const auto& row : kRows) {
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", row[0]);
      ImGui::TableSetColumnIndex(1);
      ImGui::TextUnformatted(row[1]);
    }
    ImGui::EndTable();
  }
  ImGui::End();
}

}  // namespace twinlabel::ui
