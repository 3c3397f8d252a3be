// The viewport: the current frame as a texture, the twin overlay rendered from K at the working pose, zoom/pan,
// and the manual-alignment gestures (left drag rotate, right drag translate, wheel along the ray, Alt+wheel zoom,
// middle drag pan). Landmark mode turns left clicks into twin/image picks.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "labelling/see_through_overlay.h"
#include "session/manipulation.h"
#include "session/registration_preview.h"
#include "session/residual_colors.h"
#include "session/twin_view.h"
#include "session/view_crop.h"
#include "ui/contour_view.h"
#include "ui/panels.h"
#include "ui/pose_preview_bar.h"
#include "ui/view_pixels.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

// The pinhole pixel for an image pixel (the raw frame is distorted; the undistorted one is already pinhole).
Eigen::Vector2d PinholePixel(const AppState& app, const Eigen::Vector2d& px) {
  return PinholeFromShown(app.view, app.session->camera(), px);
}

void Toolbar(AppState& app, int img_w, int img_h) {
  ViewState& v = app.view;
  if (ImGui::Checkbox("Undistort", &v.undistort)) {
    app.undistort_flag->store(v.undistort);
    app.requested_frame = -1;  // re-fetch
  }
  ImGui::SameLine();
  ImGui::Checkbox("Overlay", &v.show_overlay);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::SliderFloat("##opacity", &v.overlay_opacity, 0.0f, 1.0f, "alpha %.2f");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  int mode = static_cast<int>(v.mode);
  if (ImGui::Combo("##mode", &mode, "solid\0transparent\0wireframe\0silhouette\0see-through\0")) {
    v.mode = static_cast<RenderMode>(mode);
    app.overlay_dirty = true;
  }
  ImGui::SameLine();
  ImGui::Checkbox("Labels", &v.show_labels);
  ImGui::SameLine();
  if (ImGui::Checkbox("Crop", &v.crop_to_twin)) v.cropped_frame = -1;
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("keep the view on the twin's region (refitted at each frame)");
  ImGui::SameLine();
  if (ImGui::Button("Fit")) {
    v.fit_pending = true;
    v.crop_to_twin = false;
  }
  ImGui::SameLine();
  if (ImGui::Button("100%")) {
    const float cx = v.canvas_w * 0.5f, cy = v.canvas_h * 0.5f;
    v.pan_x = std::floor(cx - (cx - v.pan_x) / v.zoom);
    v.pan_y = std::floor(cy - (cy - v.pan_y) / v.zoom);
    v.zoom = 1.0f;
    v.auto_fit = false;
  }
  ImGui::SameLine();
  ImGui::Text("%.0f%%  %dx%d", v.zoom * 100.0f, img_w, img_h);
  if (app.contour_draw.drawing) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.4f, 1, 0.6f, 1), "  CONTOUR (%s): click/drag, Enter, Esc",
                       app.contour_draw.structure.c_str());
  } else if (app.roi.drawing) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.55f, 0.15f, 1), "  REGION: click vertices (Backspace, Esc)");
  } else if (app.landmarks.active) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.8f, 0.2f, 1), "  LANDMARKS: twin, then %s",
                       app.landmarks.mode == LandmarkMode::kPoint ? "cloud" : "image");
  }
}

// The camera the overlay is rendered with: the image's own, or, while the coarse level of detail is drawn, the image
// scaled to the zoom it is shown at (one texel per screen pixel; llvmpipe's cost is in the fill).
CameraModel OverlayCamera(const CameraModel& pinhole, bool coarse, float zoom) {
  if (!coarse || zoom >= 0.9f) return pinhole;
  const double s = std::clamp(static_cast<double>(zoom), 0.25, 1.0);
  const int w = std::max(16, static_cast<int>(std::lround(pinhole.width * s)));
  const int h = std::max(16, static_cast<int>(std::lround(pinhole.height * s)));
  return pinhole.Scaled(double(w) / pinhole.width, double(h) / pinhole.height);
}

// Renders the twin overlay when something it shows changed; returns whether the overlay texture is one of this
// image (at its own size, or reduced while dragging).
bool RenderOverlayIfNeeded(AppState& app, const CameraModel& pinhole) {
  if (!app.session->twin() || !app.session->has_pose()) return false;
  static Rigid3 last_pose;
  static std::vector<StructureStyle> last_styles;
  static RenderMode last_mode = RenderMode::kSolid;
  const Rigid3& pose = app.session->pose();
  bool styles_changed = last_styles.size() != app.styles.size();
  for (size_t i = 0; !styles_changed && i < app.styles.size(); ++i)
    styles_changed = app.styles[i].visible != last_styles[i].visible ||
                     app.styles[i].opacity != last_styles[i].opacity ||
                     app.styles[i].color != last_styles[i].color;
  // While a mouse gesture moves the twin, the coarse level of detail; the full meshes once the pose has rested for
  // kSettleS (the mouse stopped, still held) or the gesture ended.
  constexpr double kSettleS = 0.15;
  static double last_change_s = -1e9;
  static bool last_coarse = false;
  const bool pose_changed = !pose.IsApprox(last_pose, 1e-12, 1e-12);
  if (pose_changed) last_change_s = app.now_s;
  const DragState::Kind kind = app.drag.kind;
  const bool gesture = kind == DragState::Kind::kRotate || kind == DragState::Kind::kRoll ||
                       kind == DragState::Kind::kTranslate || kind == DragState::Kind::kWheel;
  const bool coarse = app.force_coarse_overlay || (gesture && app.now_s - last_change_s < kSettleS);
  const CameraModel camera = OverlayCamera(pinhole, coarse, app.view.zoom);
  const bool dirty = app.overlay_dirty || app.force_overlay_render || styles_changed || last_mode != app.view.mode ||
                     pose_changed || (last_coarse && !coarse) || app.renderer->width() != camera.width ||
                     app.renderer->height() != camera.height;
  if (!dirty) return true;
  TwinRenderOptions options;
  options.coarse = coarse;
  last_coarse = coarse;
  options.mode = app.view.mode;
  options.styles = app.styles;
  options.contour_px = app.view.contour_px;
  if (options.mode == RenderMode::kSeeThrough) options.order = SeeThroughOrder(*app.session->twin(), {});
  app.renderer->Render(camera, pose, options);
  last_pose = pose;
  last_styles = app.styles;
  last_mode = app.view.mode;
  app.overlay_dirty = false;
  return true;
}

// Crop to the twin: refit the view when the frame changed (not while the twin is being dragged, so the grabbed
// point stays under the cursor).
void ApplyCrop(AppState& app, const CameraModel& pinhole) {
  ViewState& v = app.view;
  Session& s = *app.session;
  if (!v.crop_to_twin || v.cropped_frame == s.frame() || s.editing() || !s.twin() || !s.has_pose()) return;
  v.cropped_frame = s.frame();
  if (auto box = ProjectedTwinBox(*s.twin(), s.pose(), pinhole)) {
    const ViewFit fit = FitBoxInCanvas(*box, v.canvas_w, v.canvas_h);
    v.zoom = fit.zoom;
    v.pan_x = fit.pan_x;
    v.pan_y = fit.pan_y;
    v.fit_pending = false;
    v.auto_fit = false;
  }
}

// Structure names at their projected centroids (visible structures in front of the camera).
void DrawStructureLabels(AppState& app, ImDrawList* dl, const ImVec2& origin, const CameraModel& pinhole) {
  const PatientTwin* twin = app.session->twin();
  if (!twin || !app.session->has_pose()) return;
  // Centroids are computed once per twin (a relinked twin differs in address or vertex counts).
  static const PatientTwin* cached_twin = nullptr;
  static size_t cached_vertices = 0;
  static std::vector<Eigen::Vector3d> centroids;
  size_t vertices = 0;
  for (const TwinStructure& st : twin->structures) vertices += st.mesh.positions.size();
  if (cached_twin != twin || cached_vertices != vertices || centroids.size() != twin->structures.size()) {
    centroids.clear();
    for (const TwinStructure& st : twin->structures) centroids.push_back(st.mesh.Centroid());
    cached_twin = twin;
    cached_vertices = vertices;
  }
  for (size_t i = 0; i < twin->structures.size(); ++i) {
    const TwinStructure& st = twin->structures[i];
    if (!st.visible || (i < app.styles.size() && !app.styles[i].visible)) continue;
    const Eigen::Vector3d c = app.session->pose() * centroids[i];
    if (c.z() <= 1e-6) continue;
    const Eigen::Vector2d px = pinhole.ProjectPinhole(c);
    const ImVec2 at = ScreenFromPixel(app.view, origin, px.x(), px.y());
    const ImVec2 text = ImGui::CalcTextSize(st.name.c_str());
    const ImVec2 a(at.x - text.x * 0.5f - 3, at.y - text.y * 0.5f - 1);
    dl->AddRectFilled(a, ImVec2(a.x + text.x + 6, a.y + text.y + 2), IM_COL32(0, 0, 0, 160), 3);
    dl->AddText(ImVec2(a.x + 3, a.y + 1), IM_COL32(255, 255, 255, 255), st.name.c_str());
  }
}

// The region of interest (raw pixels) on the screen, through the undistortion when the view is undistorted.
ImVec2 ScreenFromRaw(const AppState& app, const ImVec2& origin, const Eigen::Vector2d& raw) {
  return ScreenFromRawPixel(app.view, app.session->camera(), origin, raw);
}

// The region being drawn (vertices, the edge to the cursor) or the closed one of this sequence (dimmed when unused).
void DrawRoi(AppState& app, ImDrawList* dl, const ImVec2& origin) {
  const RoiState& roi = app.roi;
  if (roi.vertices.empty() || roi.sequence_id != app.session->sequence().id) return;
  const ImU32 color = roi.drawing || roi.use ? IM_COL32(255, 140, 40, 255) : IM_COL32(255, 140, 40, 110);
  std::vector<ImVec2> pts;
  for (const auto& v : roi.vertices) pts.push_back(ScreenFromRaw(app, origin, v));
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color, roi.closed ? ImDrawFlags_Closed : 0, 2.0f);
  if (!roi.drawing) return;
  dl->AddLine(pts.back(), ImGui::GetIO().MousePos, IM_COL32(255, 140, 40, 140), 1.0f);
  for (size_t i = 0; i < pts.size(); ++i) dl->AddCircleFilled(pts[i], i == 0 ? 6.0f : 3.5f, color);
}

void HandleAlignment(AppState& app, const ImVec2& origin, const CameraModel& pinhole) {
  ImGuiIO& io = ImGui::GetIO();
  Session& session = *app.session;
  const PatientTwin* twin = session.twin();
  DragState& drag = app.drag;
  ViewState& v = app.view;
  const bool hovered = ImGui::IsItemHovered();
  const double scale = ModifierScale(io.KeyShift, io.KeyCtrl);
  const Eigen::Vector2d mouse_px = PinholePixel(app, PixelFromScreen(v, origin, io.MousePos));

  // View navigation: middle drag pans, Alt+wheel zooms about the cursor.
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Middle)) drag.kind = DragState::Kind::kPan;
  if (drag.kind == DragState::Kind::kPan) {
    v.pan_x += io.MouseDelta.x;
    v.pan_y += io.MouseDelta.y;
    v.auto_fit = false;
    if (!ImGui::IsMouseDown(ImGuiMouseButton_Middle)) drag.kind = DragState::Kind::kNone;
  }
  if (hovered && io.MouseWheel != 0 && io.KeyAlt) {
    const float factor = io.MouseWheel > 0 ? 1.25f : 0.8f;
    const float new_zoom = std::clamp(v.zoom * factor, 0.05f, 32.0f);
    const float mx = io.MousePos.x - origin.x, my = io.MousePos.y - origin.y;
    v.pan_x = mx - (mx - v.pan_x) * new_zoom / v.zoom;
    v.pan_y = my - (my - v.pan_y) * new_zoom / v.zoom;
    v.zoom = new_zoom;
    v.fit_pending = false;
    v.auto_fit = false;
  }
  // Drawing a region of interest (the Register tab): left click adds a vertex (on the first one: closes), right
  // click closes, Backspace drops the last vertex, Esc cancels. Nothing else reacts to the mouse meanwhile.
  if (app.roi.drawing) {
    RoiState& roi = app.roi;
    const CameraModel& cam = session.camera();
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left))
      AddRoiVertex(roi, RawFromPinholePixel(cam, mouse_px), 6.0 / std::max(0.05f, v.zoom));
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right)) CloseRoi(roi);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Backspace))) UndoRoiVertex(roi);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) ClearRoi(roi);
    return;
  }
  // Drawing or editing observed contours (ui/contour_view.h) takes the mouse before the alignment gestures.
  if (HandleContourInput(app, origin, hovered)) return;
  if (!twin || !session.has_pose()) return;

  // Landmark picking: first a twin point, then its image side (the pixel, or the stereo cloud point there); the
  // pairs are solved as soon as there are enough and the result replaces the pose preview.
  if (app.landmarks.active) {
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
      LandmarkState& lm = app.landmarks;
      Status status;
      if (lm.pairs.empty() || lm.pairs.back().has_pixel) {
        if (auto hit = PickTwin(*twin, session.pose(), pinhole, mouse_px))
          status = BeginLandmarkPair(lm, session, hit->point_in_twin);
        else
          status = Status::Error("no twin surface under the cursor");
      } else {
        status = CompleteLandmarkPair(lm, session, mouse_px, app.stereo_cloud.get());
        if (status.ok()) RefreshLandmarkPreview(app.preview, lm);
      }
      if (!status.ok()) lm.message = status.message();
    }
    return;
  }

  const Eigen::Vector3d centroid = session.twin_centroid();
  // Begin a gesture: left drag rotates about the twin point under the press (else the centroid); Ctrl+left drag
  // rolls like a dial about the viewing ray through the centroid, the twin following the cursor's angle around it
  // (as VTK / ParaView's trackball "spin"); right drag translates the grabbed point.
  if (hovered && drag.kind == DragState::Kind::kNone &&
      (ImGui::IsMouseClicked(ImGuiMouseButton_Left) || ImGui::IsMouseClicked(ImGuiMouseButton_Right))) {
    const bool left = ImGui::IsMouseClicked(ImGuiMouseButton_Left);
    drag.kind = !left ? DragState::Kind::kTranslate : io.KeyCtrl ? DragState::Kind::kRoll : DragState::Kind::kRotate;
    drag.start_x = io.MousePos.x;
    drag.start_y = io.MousePos.y;
    drag.start_pose = session.pose();
    auto hit = drag.kind == DragState::Kind::kRoll ? std::nullopt : PickTwin(*twin, session.pose(), pinhole, mouse_px);
    drag.grabbed_in_twin = hit ? hit->point_in_twin : centroid;
    drag.grabbed_px = pinhole.ProjectPinhole(session.pose() * drag.grabbed_in_twin);
    const ImageBox box = ProjectedBox(TwinViewPoints(*twin, 4000), session.pose(), pinhole);
    const double diameter = box.valid ? box.Size().maxCoeff() : 0.0;
    drag.radians_per_px = RotationDegreesPerPixel(diameter) * M_PI / 180.0;
    session.BeginPoseEdit();
  }
  if (drag.kind == DragState::Kind::kRotate || drag.kind == DragState::Kind::kRoll ||
      drag.kind == DragState::Kind::kTranslate) {
    const bool left = drag.kind != DragState::Kind::kTranslate;
    const Eigen::Vector2d start_px =
        PinholePixel(app, PixelFromScreen(v, origin, ImVec2(drag.start_x, drag.start_y)));
    const double fine = io.KeyShift ? 0.1 : 1.0;
    if (drag.kind == DragState::Kind::kRotate) {
      const Eigen::Quaterniond q = DragRotation(mouse_px - start_px, drag.radians_per_px * fine);
      session.UpdatePoseEdit(RotateAboutPivot(drag.start_pose, q, drag.grabbed_in_twin));
    } else if (drag.kind == DragState::Kind::kRoll) {
      const double angle = RollAngle(drag.grabbed_px, start_px, mouse_px, drag.radians_per_px);
      session.UpdatePoseEdit(RollAboutPivot(drag.start_pose, fine * angle, drag.grabbed_in_twin));
    } else {
      const Eigen::Vector2d target = drag.grabbed_px + scale * (mouse_px - start_px);
      session.UpdatePoseEdit(TranslateInImagePlane(drag.start_pose, pinhole, drag.grabbed_in_twin, target));
    }
    if (!ImGui::IsMouseDown(left ? ImGuiMouseButton_Left : ImGuiMouseButton_Right)) {
      const char* label = drag.kind == DragState::Kind::kRotate ? "rotate twin"
                          : drag.kind == DragState::Kind::kRoll ? "roll twin" : "move twin";
      drag.kind = DragState::Kind::kNone;
      app.Report(session.EndPoseEdit(label));
    }
  }
  // Wheel: along the viewing ray through the surface point under the cursor (else the centroid); a burst of wheel
  // events is one undo step.
  if (hovered && io.MouseWheel != 0 && !io.KeyAlt && drag.kind == DragState::Kind::kNone) {
    drag.kind = DragState::Kind::kWheel;
    auto hit = PickTwin(*twin, session.pose(), pinhole, mouse_px);
    drag.grabbed_in_twin = hit ? hit->point_in_twin : centroid;
    session.BeginPoseEdit();
  }
  if (drag.kind == DragState::Kind::kWheel) {
    if (io.MouseWheel != 0 && !io.KeyAlt) {
      const double depth = (session.pose() * drag.grabbed_in_twin).norm();
      session.UpdatePoseEdit(MoveAlongRay(session.pose(), drag.grabbed_in_twin, -io.MouseWheel * 0.03 * depth * scale));
      drag.last_wheel_s = app.now_s;
    } else if (app.now_s - drag.last_wheel_s > 0.4) {
      drag.kind = DragState::Kind::kNone;
      app.Report(session.EndPoseEdit("move twin along ray"));
    }
  }
}

ImU32 ResidualColor32(double residual, double scale, int alpha = 255) {
  const Eigen::Vector3f c = ResidualColor(residual, scale);
  return IM_COL32(static_cast<int>(c.x() * 255), static_cast<int>(c.y() * 255), static_cast<int>(c.z() * 255), alpha);
}

// The residual colour map's legend: a green -> red bar with its scale, at the canvas's top-right corner.
void DrawResidualLegend(ImDrawList* dl, const ViewState& v, LandmarkMode mode) {
  const double scale = LandmarkResidualScale(mode);
  const float w = 120, h = 10, right = v.canvas_x + v.canvas_w - 12, top = v.canvas_y + 10;
  const ImVec2 a(right - w, top + 16);
  dl->AddRectFilled(ImVec2(a.x - 6, top - 4), ImVec2(right + 6, a.y + h + 20), IM_COL32(0, 0, 0, 170), 4);
  dl->AddText(ImVec2(a.x, top), IM_COL32(230, 230, 230, 255), "pair residual");
  const int steps = 24;
  for (int i = 0; i < steps; ++i) {
    const double r0 = scale * i / steps, r1 = scale * (i + 1) / steps;
    dl->AddRectFilledMultiColor(ImVec2(a.x + w * i / steps, a.y), ImVec2(a.x + w * (i + 1) / steps, a.y + h),
                                ResidualColor32(r0, scale), ResidualColor32(r1, scale), ResidualColor32(r1, scale),
                                ResidualColor32(r0, scale));
  }
  char high[32];
  std::snprintf(high, sizeof(high), ">= %.0f %s", scale, LandmarkResidualUnit(mode));
  dl->AddText(ImVec2(a.x, a.y + h + 2), IM_COL32(230, 230, 230, 255), "0");
  dl->AddText(ImVec2(right - ImGui::CalcTextSize(high).x, a.y + h + 2), IM_COL32(230, 230, 230, 255), high);
}

// Landmarks of the current frame: the twin points at the working pose (blue, numbered), their image sides (dots),
// and, once solved, the twin points at the proposed pose (crosses) with residual lines from the image sides, both
// coloured by the pair's residual. In 3D-3D mode the stereo cloud is drawn faintly: clicks must land on it.
void DrawLandmarks(AppState& app, ImDrawList* dl, const ImVec2& origin, const CameraModel& pinhole) {
  Session& session = *app.session;
  const LandmarkState& lm = app.landmarks;
  const ViewState& v = app.view;
  if (!session.twin() || !session.has_pose()) return;
  if (lm.active && lm.mode == LandmarkMode::kPoint && app.stereo_cloud &&
      app.stereo_cloud->sequence_id == session.sequence().id && app.stereo_cloud->frame == session.frame()) {
    const std::vector<Eigen::Vector3d>& points = app.stereo_cloud->points;
    const size_t step = std::max<size_t>(1, points.size() / 4000);
    for (size_t i = 0; i < points.size(); i += step) {
      if (points[i].z() <= 1e-6) continue;
      const Eigen::Vector2d px = pinhole.ProjectPinhole(points[i]);
      dl->AddRectFilled(ScreenFromPixel(v, origin, px.x() - 0.5, px.y() - 0.5),
                        ScreenFromPixel(v, origin, px.x() + 0.5, px.y() + 0.5), IM_COL32(210, 130, 255, 150));
    }
  }
  if (lm.pairs.empty() || lm.sequence_id != session.sequence().id || lm.frame != session.frame()) return;
  const LandmarkSolution* sol = lm.solution ? &*lm.solution : nullptr;
  const double scale = LandmarkResidualScale(lm.mode);
  for (size_t i = 0; i < lm.pairs.size(); ++i) {
    const LandmarkPair& lp = lm.pairs[i];
    const Eigen::Vector3d at_working = session.pose() * lp.point_in_twin;
    if (at_working.z() <= 1e-6) continue;
    const Eigen::Vector2d tw = pinhole.ProjectPinhole(at_working);
    const ImVec2 a = ScreenFromPixel(v, origin, tw.x(), tw.y());
    dl->AddCircle(a, 5, IM_COL32(80, 200, 255, 255), 12, 2);
    dl->AddText(ImVec2(a.x + 6, a.y - 14), IM_COL32(80, 200, 255, 255), std::to_string(i + 1).c_str());
    if (!lp.has_pixel) continue;
    const ImVec2 b = ScreenFromPixel(v, origin, lp.pixel.x(), lp.pixel.y());
    const double residual = sol && i < sol->residuals.size() ? sol->residuals[i] : std::nan("");
    if (!sol) {
      dl->AddLine(a, b, IM_COL32(255, 200, 40, 160), 1.5f);
      dl->AddCircleFilled(b, 4, IM_COL32(255, 200, 40, 255));
      continue;
    }
    dl->AddLine(a, b, IM_COL32(160, 160, 160, 110), 1.0f);
    const Eigen::Vector3d at_proposed = sol->cam_from_twin * lp.point_in_twin;
    if (at_proposed.z() > 1e-6) {
      const Eigen::Vector2d pp = pinhole.ProjectPinhole(at_proposed);
      const ImVec2 c = ScreenFromPixel(v, origin, pp.x(), pp.y());
      const ImU32 color = ResidualColor32(residual, scale);
      dl->AddLine(b, c, color, 2.5f);
      dl->AddLine(ImVec2(c.x - 4, c.y - 4), ImVec2(c.x + 4, c.y + 4), color, 2.0f);
      dl->AddLine(ImVec2(c.x - 4, c.y + 4), ImVec2(c.x + 4, c.y - 4), color, 2.0f);
    }
    dl->AddCircleFilled(b, 5, ResidualColor32(residual, scale));
    dl->AddCircle(b, 5, IM_COL32(0, 0, 0, 200), 12, 1);
  }
  if (sol) DrawResidualLegend(dl, v, lm.mode);
}

}  // namespace

void DrawViewportPanel(AppState& app) {
  if (!app.session) {
    ImGui::TextWrapped("No project. Open or create one in the Project tab (Ctrl+O).");
    if (!app.open_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", app.open_error.c_str());
    return;
  }
  Session& session = *app.session;
  if (!session.has_camera()) {
    ImGui::TextWrapped("The sequence has no camera (no calibration and no video). See the Project tab.");
    return;
  }
  const CameraModel pinhole = session.camera().WithoutDistortion();
  const int img_w = pinhole.width, img_h = pinhole.height;
  Toolbar(app, img_w, img_h);

  ImVec2 origin = ImGui::GetCursorScreenPos();
  ImVec2 size = ImGui::GetContentRegionAvail();
  // A registration's proposal bar goes under the image, never over it.
  const float bar_h = PosePreviewBarHeight(app);
  if (bar_h > 0) size.y -= bar_h + ImGui::GetStyle().ItemSpacing.y;
  size.x = std::max(size.x, 50.0f);
  size.y = std::max(size.y, 50.0f);
  ViewState& v = app.view;
  if (v.auto_fit && (std::abs(size.x - v.canvas_w) > 0.5f || std::abs(size.y - v.canvas_h) > 0.5f))
    v.fit_pending = true;
  v.canvas_x = origin.x;
  v.canvas_y = origin.y;
  v.canvas_w = size.x;
  v.canvas_h = size.y;
  if (v.fit_pending) {
    v.zoom = std::min(size.x / img_w, size.y / img_h);
    v.pan_x = std::floor((size.x - img_w * v.zoom) * 0.5f);
    v.pan_y = std::floor((size.y - img_h * v.zoom) * 0.5f);
    v.fit_pending = false;
    v.auto_fit = true;
  }
  ApplyCrop(app, pinhole);
  ImGui::InvisibleButton("##canvas", size,
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                             ImGuiButtonFlags_MouseButtonMiddle);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y), true);
  dl->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(20, 20, 24, 255));
  const ImVec2 p0(origin.x + v.pan_x, origin.y + v.pan_y);
  const ImVec2 p1(p0.x + img_w * v.zoom, p0.y + img_h * v.zoom);
  if (app.frame_texture) {
    dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(app.frame_texture)), p0, p1);
  } else {
    dl->AddRect(p0, p1, IM_COL32(90, 90, 90, 255));
    const char* text = session.video() ? "decoding..." : "video missing: relink it in the Project tab";
    dl->AddText(ImVec2(p0.x + 10, p0.y + 10), IM_COL32(220, 220, 220, 255), text);
  }
  HandleAlignment(app, origin, pinhole);
  if (v.show_overlay) {
    const bool overlay_ready = RenderOverlayIfNeeded(app, pinhole);
    if (overlay_ready && session.twin() && app.renderer->texture()) {
      const int alpha = static_cast<int>(std::clamp(v.overlay_opacity, 0.0f, 1.0f) * 255.0f);
      dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(app.renderer->texture())), p0, p1,
                   ImVec2(0, 0), ImVec2(1, 1), IM_COL32(255, 255, 255, alpha));
    }
  }
  DrawPosePreviewGhost(app, dl, p0, p1, pinhole);
  if (v.show_labels) DrawStructureLabels(app, dl, origin, pinhole);
  DrawLandmarks(app, dl, origin, pinhole);
  DrawRoi(app, dl, origin);
  DrawContourOverlay(app, dl, origin);
  if (!app.frame_error.empty())
    dl->AddText(ImVec2(origin.x + 8, origin.y + size.y - 22), IM_COL32(255, 110, 110, 255), app.frame_error.c_str());
  if (app.drag.kind != DragState::Kind::kNone && app.drag.kind != DragState::Kind::kPan)
    dl->AddText(ImVec2(origin.x + 8, origin.y + 6), IM_COL32(255, 230, 120, 255),
                ImGui::GetIO().KeyShift ? "fine" : (ImGui::GetIO().KeyCtrl ? "coarse" : "aligning"));
  dl->PopClipRect();
  app.layout_report.canvas = {origin.x, origin.y, origin.x + size.x, origin.y + size.y};
  app.layout_report.image = {p0.x, p0.y, p1.x, p1.y};
  DrawPosePreviewBar(app);
}

}  // namespace twinlabel::ui
