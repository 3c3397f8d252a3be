// Twin structures: colour, opacity and visibility per structure (stored in the project), and the render mode.
#include <imgui.h>

#include "ui/panels.h"
#include "ui/shape_panel.h"

namespace twinlabel::ui {

void DrawStructuresPanel(AppState& app) {
  if (!app.session || !app.session->twin()) {
    ImGui::TextDisabled("no twin loaded");
    return;
  }
  Session& s = *app.session;
  PatientTwin& twin = *s.mutable_twin();
  ImGui::TextWrapped("%s: %zu structures, %zu faces", twin.name.c_str(), twin.structures.size(), twin.NumFaces());
  int mode = static_cast<int>(app.view.mode);
  if (ImGui::Combo("mode", &mode, "solid\0transparent\0wireframe\0silhouette\0see-through\0"))
    app.view.mode = static_cast<RenderMode>(mode);
  if (app.view.mode == RenderMode::kSilhouette) ImGui::SliderInt("contour px", &app.view.contour_px, 1, 6);
  ImGui::Separator();
  auto record = s.store().GetTwin(s.sequence().twin_id);
  for (size_t i = 0; i < twin.structures.size() && i < app.styles.size(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    StructureStyle& st = app.styles[i];
    bool changed = ImGui::Checkbox("##vis", &st.visible);
    ImGui::SameLine();
    changed |= ImGui::ColorEdit3("##color", st.color.data(), ImGuiColorEditFlags_NoInputs);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    changed |= ImGui::SliderFloat("##opacity", &st.opacity, 0.0f, 1.0f, "%.2f");
    const bool commit = changed && !ImGui::IsItemActive() ? true : ImGui::IsItemDeactivatedAfterEdit();
    ImGui::SameLine();
    ImGui::Text("%zu %s", i + 1, twin.structures[i].name.c_str());  // the role in the tooltip: the panel is narrow
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("role: %s", RoleName(twin.structures[i].role));
    twin.structures[i].visible = st.visible;  // picking follows visibility
    if (commit && record.ok()) {
      app.Report(s.store().SetStructureDisplay(s.sequence().twin_id, static_cast<int>(i), st.color, st.opacity,
                                               st.visible));
    }
    ImGui::PopID();
  }
  ImGui::Separator();
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
  ImGui::TextWrapped("1-9 toggle structures; opacity is used in the see-through mode (the default: internal "
                     "structures show through the parenchyma, as `twinlabel render`) and the transparent one");
  ImGui::PopStyleColor();
  ImGui::Separator();
  DrawShapeSection(app);
}

}  // namespace twinlabel::ui
