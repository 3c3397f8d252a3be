#include "ui/contour_view.h"

#include <imgui.h>

#include <algorithm>

#include "session/pose_preview.h"
#include "ui/view_pixels.h"

namespace twinlabel::ui {
namespace {

// Screen radius within which a vertex or a contour line is under the cursor.
constexpr float kVertexPickScreenPx = 7.0f;
constexpr float kLinePickScreenPx = 5.0f;

// The structure's colour (the Twin section's, which mirrors the twin), white for a name the twin lacks.
ImU32 StructureColor(const AppState& app, const std::string& name, int alpha = 255) {
  const PatientTwin* twin = app.session->twin();
  if (twin)
    for (size_t i = 0; i < twin->structures.size(); ++i)
      if (twin->structures[i].name == name) {
        const Eigen::Vector3f c = i < app.styles.size() ? app.styles[i].color : twin->structures[i].color;
        return IM_COL32(static_cast<int>(255 * std::clamp(c.x(), 0.0f, 1.0f)),
                        static_cast<int>(255 * std::clamp(c.y(), 0.0f, 1.0f)),
                        static_cast<int>(255 * std::clamp(c.z(), 0.0f, 1.0f)), alpha);
      }
  return IM_COL32(255, 255, 255, alpha);
}

bool EditingContours(const AppState& app) { return app.contour_panel_frame == ImGui::GetFrameCount(); }

// The screen position of the cursor as a raw video pixel.
Eigen::Vector2d MouseRaw(const AppState& app, const ImVec2& origin) {
  const Eigen::Vector2d shown = PixelFromScreen(app.view, origin, ImGui::GetIO().MousePos);
  return RawFromShown(app.view, app.session->camera(), shown);
}

// Raw-pixel radius of a screen radius at the current zoom.
double RawRadius(const AppState& app, float screen_px) { return screen_px / std::max(0.05f, app.view.zoom); }

bool KeyPressed(ImGuiKey key) { return ImGui::IsKeyPressed(ImGui::GetKeyIndex(key), false); }

bool HandleDrawing(AppState& app, const ImVec2& origin, bool hovered) {
  ContourDrawState& d = app.contour_draw;
  const Eigen::Vector2d mouse = MouseRaw(app, origin);
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
    // A click on the first point of a closed outline with enough points finishes it.
    if (d.closed && d.points.size() >= 3) {
      const ImVec2 first = ScreenFromRawPixel(app.view, app.session->camera(), origin, d.points.front());
      const ImVec2 m = ImGui::GetIO().MousePos;
      const float dx = first.x - m.x, dy = first.y - m.y;
      if (dx * dx + dy * dy <= kVertexPickScreenPx * kVertexPickScreenPx) {
        FinishContourDrawing(app);
        return true;
      }
    }
    AddContourPoint(d, mouse);
    d.freehand = true;
  } else if (d.freehand && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
    AddFreehandPoint(d, mouse, RawRadius(app, static_cast<float>(kFreehandSpacingScreenPx)));
  }
  if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) d.freehand = false;
  if (!ImGui::GetIO().WantTextInput) {
    if (KeyPressed(ImGuiKey_Enter) || KeyPressed(ImGuiKey_KeyPadEnter)) FinishContourDrawing(app);
    else if (KeyPressed(ImGuiKey_Escape)) {
      CancelContourDrawing(d);
      app.Flash("contour drawing cancelled", 1.5);
    } else if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Backspace))) {
      RemoveLastContourPoint(d);
    }
  }
  return true;  // nothing else reacts to the mouse while drawing
}

bool HandleEditing(AppState& app, const ImVec2& origin, bool hovered) {
  Session& s = *app.session;
  ContourDrawState& d = app.contour_draw;
  const std::vector<ObservedContour>& contours = s.FrameContours(s.frame());
  const Eigen::Vector2d mouse = MouseRaw(app, origin);
  // A vertex drag in progress: follows the cursor, stored at the release (one undo step).
  if (d.dragged_vertex >= 0) {
    d.dragged_to = mouse;
    if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) return true;
    const int vertex = d.dragged_vertex;
    d.dragged_vertex = -1;
    for (const ObservedContour& c : contours) {
      if (c.id != d.selected_id || vertex >= static_cast<int>(c.points_px.size())) continue;
      if ((c.points_px[vertex] - mouse).norm() < 1e-6) break;
      auto moved = WithVertexMoved(c, vertex, mouse);
      if (app.Report(moved.status())) app.Report(s.EditContour(*moved));
      break;
    }
    return true;
  }
  if (contours.empty()) return false;
  const auto vertex = NearestContourVertex(contours, mouse, RawRadius(app, kVertexPickScreenPx));
  if (!ImGui::GetIO().WantTextInput && KeyPressed(ImGuiKey_Delete)) {
    if (hovered && vertex) {
      auto removed = WithVertexRemoved(contours[vertex->contour], vertex->vertex);
      if (app.Report(removed.status())) app.Report(s.EditContour(*removed));
      d.selected_id = contours[vertex->contour].id;
    } else if (d.selected_id != 0) {
      DeleteSelectedContour(app);
    }
    return true;
  }
  if (!hovered || !ImGui::IsMouseClicked(ImGuiMouseButton_Left) || ImGui::GetIO().KeyCtrl) return false;
  if (vertex) {
    d.selected_id = contours[vertex->contour].id;
    d.dragged_vertex = vertex->vertex;
    d.dragged_to = contours[vertex->contour].points_px[vertex->vertex];
    return true;
  }
  if (auto line = NearestContour(contours, mouse, RawRadius(app, kLinePickScreenPx))) {
    d.selected_id = contours[*line].id;
    return true;
  }
  return false;
}

}  // namespace

std::string DefaultContourStructure(const PatientTwin& twin) {
  for (const TwinStructure& st : twin.structures)
    if (st.role == StructureRole::kTumour) return st.name;
  return twin.structures.empty() ? std::string() : twin.structures.front().name;
}

void StartContourDrawing(AppState& app) {
  if (!app.session || !app.session->twin()) {
    app.Flash("open a sequence with a twin to draw contours");
    return;
  }
  Session& s = *app.session;
  ContourDrawState& d = app.contour_draw;
  bool known = false;
  for (const TwinStructure& st : s.twin()->structures) known |= st.name == d.structure;
  if (!known) d.structure = DefaultContourStructure(*s.twin());
  BeginContourDrawing(d, s.sequence().id, s.frame());
  app.roi.drawing = false;
  app.landmarks.active = false;  // the viewport's clicks go to the contour now
  app.layout.group = PanelGroup::kAlign;
  app.layout.align_tab = AlignTab::kContours;
  app.layout.Select();
  app.Flash("drawing a " + d.structure + " contour: click or drag its points, Enter finishes, Esc cancels", 4.0);
}

void FinishContourDrawing(AppState& app) {
  ContourDrawState& d = app.contour_draw;
  Session& s = *app.session;
  if (!DrawingOnFrame(d, s.sequence().id, s.frame())) {
    CancelContourDrawing(d);
    app.Flash("the drawing belonged to another frame: it was dropped");
    return;
  }
  auto contour = FinishedContour(d);
  if (!app.Report(contour.status())) return;
  auto id = s.AddContour(*contour);
  if (!app.Report(id.status())) return;
  CancelContourDrawing(d);
  d.selected_id = *id;
  app.Flash("stored " + contour->structure + " contour #" + std::to_string(*id) + " (" +
            std::to_string(contour->points_px.size()) + " points)");
}

void DeleteSelectedContour(AppState& app) {
  ContourDrawState& d = app.contour_draw;
  if (d.selected_id == 0) return;
  const int64_t id = d.selected_id;
  if (app.Report(app.session->DeleteContour(id))) {
    d.selected_id = 0;
    app.Flash("deleted contour #" + std::to_string(id));
  }
}

bool HandleContourInput(AppState& app, const ImVec2& origin, bool hovered) {
  Session& s = *app.session;
  ContourDrawState& d = app.contour_draw;
  if (d.drawing) {
    // Leaving the frame drops the drawing (it belongs to the frame it was started on).
    if (!DrawingOnFrame(d, s.sequence().id, s.frame())) {
      CancelContourDrawing(d);
      return false;
    }
    return HandleDrawing(app, origin, hovered);
  }
  if (!EditingContours(app)) {
    d.dragged_vertex = -1;
    return false;
  }
  return HandleEditing(app, origin, hovered);
}

namespace {

uint64_t TwinKey(const PatientTwin& twin) {
  return static_cast<uint64_t>(reinterpret_cast<uintptr_t>(&twin)) * 31 + twin.NumFaces();
}

void SummaryLine(const char* what, const ContourErrorFigures& f, bool stale) {
  if (f.measured == 0) {
    ImGui::TextColored(ImVec4(1, 0.6f, 0.2f, 1), "contour error %s: not measurable", what);
    if (ImGui::IsItemHovered() && !f.rows.empty()) ImGui::SetTooltip("%s", f.rows.front().problem.c_str());
    return;
  }
  ImGui::Text("contour error %s: %.2f px / %.2f mm, Hausdorff %.1f px / %.2f mm%s", what, f.mean_px, f.mean_mm,
              f.hausdorff_px, f.hausdorff_mm, stale ? " (before the drag)" : "");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("mean symmetric distance and Hausdorff of %d of %zu observed contours against the projected "
                      "outline of their structure (as `twinlabel evaluate`), mm at the structure's depth; %.0f ms",
                      f.measured, f.rows.size(), f.ms);
}

}  // namespace

const ContourErrorFigures* ContourErrorsAtWorkingPose(AppState& app, bool* stale) {
  if (stale) *stale = false;
  if (!app.session) return nullptr;
  Session& s = *app.session;
  const std::vector<ObservedContour>& contours = s.FrameContours(s.frame());
  if (contours.empty() || !s.twin() || !s.has_pose() || !s.has_camera()) return nullptr;
  ContourErrorCache& cache = app.contour_error_working;
  // While the twin is dragged the pose changes at every frame: keep the figures of the pose before the drag.
  if (s.editing() && cache.computations() > 0) {
    if (stale) *stale = true;
    return &cache.last();
  }
  return &cache.Get(s.camera(), *s.twin(), TwinKey(*s.twin()), s.sequence().id, s.frame(), s.pose(),
                    s.contours_revision(), contours);
}

const ContourErrorFigures* ContourErrorsAtPreview(AppState& app) {
  if (!app.session) return nullptr;
  Session& s = *app.session;
  const std::vector<ObservedContour>& contours = s.FrameContours(s.frame());
  if (contours.empty() || !s.twin() || !s.has_camera() || !PosePreviewApplies(app.preview, s)) return nullptr;
  return &app.contour_error_preview.Get(s.camera(), *s.twin(), TwinKey(*s.twin()), s.sequence().id, s.frame(),
                                        app.preview.cam_from_twin, s.contours_revision(), contours);
}

void DrawContourErrorSummary(AppState& app) {
  bool stale = false;
  if (const ContourErrorFigures* f = ContourErrorsAtWorkingPose(app, &stale)) SummaryLine("(working)", *f, stale);
  if (const ContourErrorFigures* f = ContourErrorsAtPreview(app)) SummaryLine("(ghost)", *f, false);
}

void DrawContourOverlay(AppState& app, ImDrawList* dl, const ImVec2& origin) {
  Session& s = *app.session;
  const ContourDrawState& d = app.contour_draw;
  const CameraModel& cam = s.camera();
  const bool editing = EditingContours(app);
  std::vector<ImVec2> pts;
  for (const ObservedContour& c : s.FrameContours(s.frame())) {
    pts.clear();
    for (size_t i = 0; i < c.points_px.size(); ++i) {
      const bool dragged = c.id == d.selected_id && static_cast<int>(i) == d.dragged_vertex;
      pts.push_back(ScreenFromRawPixel(app.view, cam, origin, dragged ? d.dragged_to : c.points_px[i]));
    }
    const bool selected = c.id == d.selected_id;
    const ImDrawFlags flags = c.closed ? ImDrawFlags_Closed : 0;
    const float w = selected ? 3.0f : 2.0f;
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(0, 0, 0, 170), flags, w + 2.0f);
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), StructureColor(app, c.structure), flags, w);
    if (selected && editing)
      for (const ImVec2& p : pts) {
        dl->AddRectFilled(ImVec2(p.x - 3, p.y - 3), ImVec2(p.x + 3, p.y + 3), IM_COL32(255, 255, 255, 230));
        dl->AddRect(ImVec2(p.x - 3, p.y - 3), ImVec2(p.x + 3, p.y + 3), IM_COL32(0, 0, 0, 230));
      }
  }
  if (!DrawingOnFrame(d, s.sequence().id, s.frame()) || d.points.empty()) return;
  pts.clear();
  for (const Eigen::Vector2d& p : d.points) pts.push_back(ScreenFromRawPixel(app.view, cam, origin, p));
  const ImU32 color = StructureColor(app, d.structure);
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(0, 0, 0, 170), 0, 4.0f);
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color, 0, 2.0f);
  dl->AddLine(pts.back(), ImGui::GetIO().MousePos, StructureColor(app, d.structure, 140), 1.0f);
  dl->AddCircleFilled(pts.front(), d.closed && pts.size() >= 3 ? 6.0f : 4.0f, color);
  for (size_t i = 1; i < pts.size(); ++i) dl->AddCircleFilled(pts[i], 2.5f, color);
}

}  // namespace twinlabel::ui
