// Align > Contours: the observed contours of the current frame (the outline of a structure as the expert sees it,
// labelling/observed_contour.h). Draw one (C), pick its structure, select one (here or by a click on the frame),
// drag or Delete its vertices on the frame, change its structure, delete it; each edit is one undoable, audited
// step (Session's contour edits). Each contour's alignment error at the working pose (and at the ghost's) is listed.
#include <imgui.h>

#include "ui/contour_view.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

void Hint(const char* text) {
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", text);
  ImGui::PopStyleColor();
}

// A combo of the twin's structure names; true when `name` changed.
bool StructureCombo(const char* label, const PatientTwin& twin, std::string& name) {
  bool changed = false;
  if (ImGui::BeginCombo(label, name.empty() ? "(pick one)" : name.c_str())) {
    for (const TwinStructure& st : twin.structures) {
      if (ImGui::Selectable(st.name.c_str(), st.name == name)) {
        changed = st.name != name;
        name = st.name;
      }
    }
    ImGui::EndCombo();
  }
  return changed;
}

void DrawingSection(AppState& app) {
  Session& s = *app.session;
  ContourDrawState& d = app.contour_draw;
  if (d.structure.empty()) d.structure = DefaultContourStructure(*s.twin());
  ImGui::SetNextItemWidth(150);
  StructureCombo("structure##new", *s.twin(), d.structure);
  ImGui::SameLine();
  ImGui::Checkbox("closed", &d.closed);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("a closed outline (the tumour's margin) or an open polyline (part of an occluding edge)");
  if (DrawingOnFrame(d, s.sequence().id, s.frame())) {
    ImGui::TextColored(ImVec4(1, 0.85f, 0.3f, 1), "drawing: %zu points", d.points.size());
    ImGui::SameLine();
    if (ImGui::SmallButton("Finish (Enter)")) FinishContourDrawing(app);
    ImGui::SameLine();
    if (ImGui::SmallButton("Cancel (Esc)")) CancelContourDrawing(d);
    Hint("click points on the frame or drag freehand; Backspace drops the last point; a click on the first point "
         "closes the outline");
  } else {
    if (ImGui::Button("Draw contour (C)")) StartContourDrawing(app);
    Hint("while this tab shows: click a contour to select it, drag a vertex to move it, Delete removes the vertex "
         "under the cursor, else the selected contour; every edit is one undo step (Ctrl+Z)");
  }
}

void ContourTable(AppState& app) {
  Session& s = *app.session;
  ContourDrawState& d = app.contour_draw;
  const std::vector<ObservedContour>& contours = s.FrameContours(s.frame());
  ImGui::Separator();
  ImGui::Text("frame %lld: %zu contours (%zu frames of the sequence have some)", static_cast<long long>(s.frame()),
              contours.size(), s.contours().size());
  if (contours.empty()) return;
  bool stale = false;
  const ContourErrorFigures* errors = ContourErrorsAtWorkingPose(app, &stale);
  const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_SizingFixedFit;
  if (ImGui::BeginTable("##contours", 4, flags)) {
    ImGui::TableSetupColumn("id");
    ImGui::TableSetupColumn("structure");
    ImGui::TableSetupColumn("pts");
    ImGui::TableSetupColumn("mean / Hausdorff");
    ImGui::TableHeadersRow();
    for (size_t i = 0; i < contours.size(); ++i) {
      const ObservedContour& c = contours[i];
      ImGui::PushID(static_cast<int>(c.id));
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      char id[32];
      std::snprintf(id, sizeof(id), "#%lld", static_cast<long long>(c.id));
      if (ImGui::Selectable(id, d.selected_id == c.id, ImGuiSelectableFlags_SpanAllColumns))
        d.selected_id = c.id;
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(c.structure.c_str());
      ImGui::TableNextColumn();
      ImGui::Text("%zu%s", c.points_px.size(), c.closed ? "" : " open");
      ImGui::TableNextColumn();
      const ContourErrorRow* row = errors && i < errors->rows.size() && errors->rows[i].contour_id == c.id
                                       ? &errors->rows[i] : nullptr;
      if (row && row->measured)
        ImGui::Text("%.2f / %.1f px", row->error.mean_px, row->error.hausdorff_px);
      else if (row)
        ImGui::TextDisabled("n/a");
      if (row && ImGui::IsItemHovered())
        ImGui::SetTooltip("%s", row->measured ? "at the working pose" : row->problem.c_str());
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  // The selected contour: its structure and closed flag, and delete.
  for (const ObservedContour& c : contours) {
    if (c.id != d.selected_id) continue;
    ImGui::Text("#%lld by %s, %s", static_cast<long long>(c.id), c.author.c_str(), c.created_at.c_str());
    ObservedContour edited = c;
    ImGui::SetNextItemWidth(150);
    if (StructureCombo("structure##selected", *s.twin(), edited.structure)) app.Report(s.EditContour(edited));
    ImGui::SameLine();
    bool closed = c.closed;
    if (ImGui::Checkbox("closed##selected", &closed)) {
      edited = c;
      edited.closed = closed;
      app.Report(s.EditContour(edited));
    }
    if (ImGui::Button("Delete contour (Del)")) DeleteSelectedContour(app);
    break;
  }
}

}  // namespace

void DrawContourPanel(AppState& app) {
  if (!app.session || !app.session->twin() || !app.session->has_camera()) {
    ImGui::TextDisabled("open a sequence with a twin and a camera");
    return;
  }
  app.contour_panel_frame = ImGui::GetFrameCount();
  DrawingSection(app);
  ContourTable(app);
  ImGui::Separator();
  DrawContourErrorSummary(app);
}

}  // namespace twinlabel::ui
