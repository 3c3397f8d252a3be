// The undo history as a list: every step of this session, the current one marked. Clicking a step undoes or redoes
// up to it (each step through the store, as Ctrl+Z / Ctrl+Shift+Z do).
#include <imgui.h>

#include <string>
#include <vector>

#include "ui/panels.h"

namespace twinlabel::ui {

void DrawHistoryPanel(AppState& app) {
  if (!app.session) {
    ImGui::TextDisabled("No project.");
    return;
  }
  Session& s = *app.session;
  const std::vector<std::string> done = s.history().UndoLabels();
  const std::vector<std::string> undone = s.history().RedoLabels();
  ImGui::TextDisabled("%zu step(s) to undo, %zu to redo; click a step to go back or forward to it", done.size(),
                      undone.size());
  ImGui::Separator();
  // Row i: the document after i steps (row 0 is the state the session opened with).
  const int current = static_cast<int>(done.size());
  const int rows = current + static_cast<int>(undone.size()) + 1;
  int target = -1;
  ImGui::BeginChild("##history");
  for (int i = 0; i < rows; ++i) {
    const std::string label = i == 0 ? "(opened)" : (i <= current ? done[i - 1] : undone[i - current - 1]);
    const std::string row = std::to_string(i) + "  " + label + "##h" + std::to_string(i);
    if (i > current) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
    if (ImGui::Selectable(row.c_str(), i == current) && i != current) target = i;
    if (i > current) ImGui::PopStyleColor();
    if (i == current && app.history_scroll_pending) {
      ImGui::SetScrollHereY(0.5f);
      app.history_scroll_pending = false;
    }
  }
  ImGui::EndChild();
  if (target < 0) return;
  // Stop at the first failure: the message shows and the list reflects where the history really is.
  for (int i = current; i > target; --i)
    if (!app.Report(s.Undo())) break;
  for (int i = current; i < target; ++i)
    if (!app.Report(s.Redo())) break;
  app.overlay_dirty = true;
  app.history_scroll_pending = true;
  app.Flash("history: step " + std::to_string(target));
}

}  // namespace twinlabel::ui
