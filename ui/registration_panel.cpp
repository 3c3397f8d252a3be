// The Register tab: registrations of the twin at the current frame, each run off the UI thread and shown as the
// pose preview's cyan ghost (session/pose_preview.h: Accept as keyframe / Use as start / Discard under the image).
// Contour snap works on any sequence; on a stereo sequence (a right view in the project) the stereo cloud inside
// the twin's projected region is reconstructed (drawn as points over the image), then registered from the working
// pose (ICP) or without any pose (global: FPFH + RANSAC + ICP). The work is in session/registration_preview.h.
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "session/cloud_residuals.h"
#include "session/registration_preview.h"
#include "session/residual_colors.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

// Disparity noise of SGBM with sub-pixel refinement (px): the depth noise of a cloud is z^2 / (f b) times this.
constexpr double kDisparityNoisePx = 0.25;

struct PanelState {
  RegistrationTask running;
  bool busy = false;
  RegistrationKind busy_kind = RegistrationKind::kContourSnap;
  std::optional<RegistrationOutcome> last;   // the last finished run (figures, message)
  std::shared_ptr<const FrameCloud> cloud;   // the last stereo cloud
  bool show_points = true;
  // Register to contours: also pull the silhouette onto the image's edges (weight per edge match; 0 = off).
  bool contour_edges = false;
  float contour_edge_weight = 1.0f;
  // Residual colour map: the cloud's drawn points coloured by their distance to the twin surface at the preview's
  // pose (or the working pose), recomputed when the pose, the cloud or the twin's visible structures change.
  bool color_by_residual = true;
  // Full scale (red) of the colour map and the "within" distance (mm); 0 = from the cloud's expected depth noise.
  float residual_scale_mm = 0;
  std::shared_ptr<const TwinSurfaceIndex> surface;
  std::string surface_key;
  std::optional<CloudResidualMap> residuals;
  std::shared_ptr<const FrameCloud> residual_cloud;  // held: a new cloud at a freed one's address is not "the same"
  std::string residual_pose_owner;
  // The stereo view of the session's sequence, loaded once per sequence (and project file).
  std::string stereo_key;
  std::optional<SequenceStereo> stereo;
  std::string stereo_error;
};

PanelState& State() {
  static PanelState state;
  return state;
}

void LoadStereo(Session& s, PanelState& st) {
  const std::string key = s.store().path() + "#" + std::to_string(s.sequence().id);
  if (key == st.stereo_key) return;
  st.stereo_key = key;
  st.stereo.reset();
  st.stereo_error.clear();
  st.cloud.reset();
  auto loaded = LoadSequenceStereo(s.store(), s.sequence());
  if (!loaded.ok()) st.stereo_error = loaded.status().message();
  else st.stereo = std::move(*loaded);
}

void Drain(AppState& app, PanelState& st) {
  app.registration_running = st.busy;
  if (!st.busy || !st.running.finished()) return;
  st.busy = false;
  app.registration_running = false;
  if (!st.running.outcome->has_value() || st.running.handle.job->state() == JobState::kCancelled) {
    app.Flash(std::string(RegistrationKindName(st.busy_kind)) + " cancelled");
    return;
  }
  RegistrationOutcome r = std::move(**st.running.outcome);
  if (!r.status.ok()) {
    app.Report(r.status);
  } else {
    if (r.cloud) {
      st.cloud = r.cloud;
      app.stereo_cloud = r.cloud;  // the Landmarks tab picks 3D-3D pairs on it
    }
    if (r.cam_from_twin) {
      char time[64];
      std::snprintf(time, sizeof(time), ", %.0f ms", r.ms);
      ShowPosePreviewAt(app.preview, r.sequence_id, r.frame, *r.cam_from_twin, r.owner, r.provenance,
                        r.figures + time, r.doubt);
    }
  }
  st.last = std::move(r);
}

// A button that is disabled with a reason (shown as its tooltip) or runs `kind`.
void RunButton(AppState& app, PanelState& st, const char* label, RegistrationKind kind, const char* what) {
  Session& s = *app.session;
  RegistrationInputs in = MakeRegistrationInputs(s, kind, st.stereo, st.cloud);
  if (kind == RegistrationKind::kObservedContours && st.contour_edges) in.contour_edge_weight = st.contour_edge_weight;
  std::string why = RegistrationRefusal(in);
  if (why.empty() && st.busy) why = std::string("busy: ") + RegistrationKindName(st.busy_kind) + " is running";
  if (why.empty() && kind != RegistrationKind::kStereoCloud && kind != RegistrationKind::kGlobal && !s.has_pose())
    why = "no working pose to start from";
  ImGui::BeginDisabled(!why.empty());
  if (ImGui::Button(label)) {
    st.busy = true;
    st.busy_kind = kind;
    RegistrationInputs run = in;
    if (kind == RegistrationKind::kStereoCloud && RoiApplies(app.roi, s.sequence().id))
      run.roi = RoiMask(app.roi, s.camera().width, s.camera().height);
    st.running = StartRegistration(app.tasks, std::move(run));
    app.registration_running = true;
  }
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("%s", why.empty() ? what : why.c_str());
}

// Every step-th point of the cloud is drawn (at most about 6000).
size_t DrawStep(const FrameCloud& cloud) { return std::max<size_t>(1, cloud.points.size() / 6000); }

// The project, sequence and twin, and which structures are visible, as the key of the surface index.
std::string SurfaceKey(Session& s, const PatientTwin& twin) {
  std::string key = s.store().path() + "#" + std::to_string(s.sequence().id) + "#" +
                    std::to_string(reinterpret_cast<uintptr_t>(&twin)) + ":";
  for (const TwinStructure& st : twin.structures) key += (st.visible ? '1' : '0');
  return key;
}

// The depth noise (mm, one sigma) expected of the cloud at its median depth: z^2 / (f b) * disparity noise.
double ExpectedDepthNoiseMm(const AppState& app, const FrameCloud& cloud) {
  const double f = app.session->camera().K()(0, 0);
  if (cloud.baseline_mm <= 0 || f <= 0) return 1.0;
  return cloud.depth_median * cloud.depth_median / (f * cloud.baseline_mm) * kDisparityNoisePx;
}

// Red from here: the user's scale, else three sigma of the expected depth noise (at least 2 mm).
double ResidualScaleMm(const AppState& app, const PanelState& st, const FrameCloud& cloud) {
  if (st.residual_scale_mm > 0) return st.residual_scale_mm;
  return std::max(2.0, std::ceil(3 * ExpectedDepthNoiseMm(app, cloud)));
}

// Brings the residual map up to date for the drawn points of the cloud at `pose` (owner: "preview" or "working").
void UpdateResiduals(AppState& app, PanelState& st, const std::shared_ptr<const FrameCloud>& cloud_ptr,
                     const Rigid3& pose, const char* owner) {
  const FrameCloud& cloud = *cloud_ptr;
  const PatientTwin& twin = *app.session->twin();
  const std::string key = SurfaceKey(*app.session, twin);
  if (key != st.surface_key) {
    st.surface_key = key;
    st.residuals.reset();
    auto made = TwinSurfaceIndex::Make(twin);
    st.surface = made.ok() ? *made : nullptr;
  }
  if (!st.surface) return;
  const double within_mm = ResidualScaleMm(app, st, cloud) / 2;
  if (st.residuals && st.residual_cloud == cloud_ptr && st.residual_pose_owner == owner &&
      st.residuals->within_mm == within_mm && st.residuals->cam_from_twin.ToMatrix4() == pose.ToMatrix4())
    return;
  std::vector<Eigen::Vector3d> drawn;
  for (size_t i = 0; i < cloud.points.size(); i += DrawStep(cloud)) drawn.push_back(cloud.points[i]);
  st.residuals = ComputeCloudResiduals(drawn, *st.surface, pose, within_mm);
  st.residual_cloud = cloud_ptr;
  st.residual_pose_owner = owner;
}

// The cloud's points over the viewport's image (a subsample): coloured by their residual when a map is given,
// else near = warm, far = cool.
void DrawCloudPoints(AppState& app, const FrameCloud& cloud, const CloudResidualMap* residuals, double scale_mm) {
  const ViewState& v = app.view;
  if (v.canvas_w <= 0 || cloud.points.empty()) return;
  const CameraModel& cam = app.session->camera();
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  dl->PushClipRect(ImVec2(v.canvas_x, v.canvas_y), ImVec2(v.canvas_x + v.canvas_w, v.canvas_y + v.canvas_h), true);
  const size_t step = DrawStep(cloud);
  const double span = std::max(1e-6, cloud.depth_max - cloud.depth_min);
  const float r = std::clamp(v.zoom * 0.8f, 1.0f, 3.0f);
  for (size_t i = 0, k = 0; i < cloud.points.size(); i += step, ++k) {
    const Eigen::Vector3d& p = cloud.points[i];
    const Eigen::Vector2d px = v.undistort ? cam.ProjectPinhole(p) : cam.Project(p);
    if (!px.allFinite()) continue;
    ImU32 color;
    if (residuals && k < residuals->distance_mm.size()) {
      const Eigen::Vector3f c = ResidualColor(residuals->distance_mm[k], scale_mm);
      color = IM_COL32(static_cast<int>(255 * c.x()), static_cast<int>(255 * c.y()), static_cast<int>(255 * c.z()), 230);
    } else {
      const float t = static_cast<float>(std::clamp((p.z() - cloud.depth_min) / span, 0.0, 1.0));
      color = IM_COL32(static_cast<int>(255 * (1 - t)), static_cast<int>(90 + 120 * t), 255 * t, 220);
    }
    dl->AddCircleFilled(ImVec2(v.canvas_x + v.pan_x + static_cast<float>((px.x() + 0.5) * v.zoom),
                               v.canvas_y + v.pan_y + static_cast<float>((px.y() + 0.5) * v.zoom)),
                        r, color, 4);
  }
  dl->PopClipRect();
}

// A horizontal colour bar of the residual ramp with its end labels.
void ResidualLegend(double scale_mm) {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float w = 120, h = 10;
  for (int i = 0; i < 24; ++i) {
    const Eigen::Vector3f c = ResidualColor(scale_mm * (i + 0.5) / 24, scale_mm);
    dl->AddRectFilled(ImVec2(p.x + w * i / 24, p.y + 2), ImVec2(p.x + w * (i + 1) / 24, p.y + 2 + h),
                      IM_COL32(static_cast<int>(255 * c.x()), static_cast<int>(255 * c.y()), static_cast<int>(255 * c.z()), 255));
  }
  ImGui::Dummy(ImVec2(w, h + 4));
  ImGui::SameLine();
  ImGui::TextDisabled("0 - %.1f mm", scale_mm);
}

void Hint(const char* text) {
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", text);
  ImGui::PopStyleColor();
}

// The region of interest for the stereo cloud: draw it on the frame (viewport clicks), use it or clear it.
void RegionRow(AppState& app) {
  Session& s = *app.session;
  RoiState& roi = app.roi;
  const bool here = roi.sequence_id == s.sequence().id;
  ImGui::SameLine();
  if (roi.drawing) {
    if (ImGui::SmallButton("Close region")) CloseRoi(roi);
    ImGui::SameLine();
    if (ImGui::SmallButton("Cancel")) ClearRoi(roi);
    Hint("click the region's vertices on the frame; click the first one (or right click) to close");
    return;
  }
  if (ImGui::SmallButton(roi.closed && here ? "Redraw region" : "Draw region")) {
    BeginRoi(roi, s.sequence().id);
    app.landmarks.active = false;  // the viewport's clicks go to the region now
  }
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("reconstruct the cloud inside a polygon you draw instead of the twin's projected region");
  if (!roi.closed || !here) return;
  ImGui::SameLine();
  ImGui::Checkbox("use##roi", &roi.use);
  ImGui::SameLine();
  if (ImGui::SmallButton("Clear##roi")) ClearRoi(roi);
  ImGui::TextDisabled("region: %zu vertices, %.0f px", roi.vertices.size(), RoiAreaPx(roi));
}

void StereoSection(AppState& app, PanelState& st) {
  Session& s = *app.session;
  ImGui::Separator();
  ImGui::TextUnformatted("Stereo");
  if (!st.stereo_error.empty()) {
    ImGui::TextColored(ImVec4(1, 0.45f, 0.45f, 1), "right view unusable:");
    ImGui::TextWrapped("%s", st.stereo_error.c_str());
  } else if (!st.stereo) {
    Hint("mono sequence: no right view in the project (`twinlabel new ... --right-video R [--stereo-calib S]`)");
  } else {
    ImGui::TextDisabled("right: %s, baseline %.1f mm",
                        std::filesystem::path(st.stereo->right_video).filename().c_str(),
                        st.stereo->stereo.right_from_left ? st.stereo->stereo.right_from_left->translation.norm() : 0.0);
  }
  RunButton(app, st, "Stereo cloud", RegistrationKind::kStereoCloud,
            RoiApplies(app.roi, s.sequence().id)
                ? "SGBM point cloud of this frame's stereo pair inside the drawn region"
                : "SGBM point cloud of this frame's stereo pair inside the twin's projected region (working pose, "
                  "dilated), or inside a region you draw");
  if (st.stereo) RegionRow(app);
  const bool cloud_here = st.cloud && st.cloud->sequence_id == s.sequence().id && st.cloud->frame == s.frame();
  if (st.cloud) {
    ImGui::SameLine();
    ImGui::Checkbox("points", &st.show_points);
    if (cloud_here) {
      ImGui::Text("%zu points, depth %.0f-%.0f mm", st.cloud->points.size(), st.cloud->depth_min, st.cloud->depth_max);
      ImGui::TextDisabled("%d px %s, %d outliers removed, %.0f ms", st.cloud->mask_pixels,
                          st.cloud->in_drawn_region ? "drawn region" : "twin region", st.cloud->removed_outliers,
                          st.cloud->ms);
      const CloudResidualMap* residuals = nullptr;
      if (st.show_points) {
        ImGui::Checkbox("colour by distance to the twin", &st.color_by_residual);
        if (st.color_by_residual) {
          // At the proposed pose when the preview belongs to this frame, else at the working pose.
          const bool at_preview = PosePreviewApplies(app.preview, s);
          if (at_preview || s.has_pose()) {
            UpdateResiduals(app, st, st.cloud, at_preview ? app.preview.cam_from_twin : s.pose(),
                            at_preview ? "preview" : "working");
            if (st.residuals) residuals = &*st.residuals;
          }
          const double scale = ResidualScaleMm(app, st, *st.cloud);
          if (residuals) {
            ResidualLegend(scale);
            ImGui::TextDisabled("red from");
            ImGui::SameLine();
            ImGui::SetNextItemWidth(90);
            float shown = static_cast<float>(scale);
            if (ImGui::DragFloat("##scale", &shown, 0.1f, 0.5f, 50.0f, "%.1f mm", ImGuiSliderFlags_Logarithmic))
              st.residual_scale_mm = shown;
            if (ImGui::IsItemHovered())
              ImGui::SetTooltip("red from here; by default three times the depth noise expected of this cloud "
                                "(%.1f mm at %.0f mm depth, %.1f mm baseline). Double-click to type.",
                                ExpectedDepthNoiseMm(app, *st.cloud), st.cloud->depth_median, st.cloud->baseline_mm);
            ImGui::SameLine();
            if (ImGui::SmallButton("auto")) st.residual_scale_mm = 0;
            char line[160];
            std::snprintf(line, sizeof(line), "at the %s pose: median %.2f mm, 90 %% %.2f mm, %.0f %% within %.1f mm",
                          st.residual_pose_owner == "preview" ? "preview" : "working", residuals->median_mm,
                          residuals->p90_mm, 100 * residuals->within_fraction, residuals->within_mm);
            Hint(line);
          } else {
            ImGui::TextDisabled("no pose to measure the cloud against");
          }
        }
        DrawCloudPoints(app, *st.cloud, residuals, ResidualScaleMm(app, st, *st.cloud));
      }
    } else {
      ImGui::TextDisabled("cloud of frame %lld (%zu points)", static_cast<long long>(st.cloud->frame),
                          st.cloud->points.size());
    }
  }
  RunButton(app, st, "Register to cloud", RegistrationKind::kCloudIcp,
            "trimmed point-to-plane ICP of the cloud onto the twin surface from the working pose; the result is "
            "the cyan ghost (provenance registered_icp)");
  ImGui::SameLine();
  RunButton(app, st, "Global", RegistrationKind::kGlobal,
            "no initial pose: FPFH features + RANSAC of the twin onto the cloud's largest surface, each hypothesis "
            "refined by ICP and judged on the twin's camera-facing side (registered_icp); a doubtful answer is "
            "labelled NOT trusted: check the ghost");
}

}  // namespace

void DrawRegistrationPanel(AppState& app) {
  PanelState& st = State();
  Drain(app, st);
  if (!app.session || !app.session->twin() || !app.session->video()) {
    ImGui::TextDisabled("open a sequence with a video and a twin");
    return;
  }
  Session& s = *app.session;
  LoadStereo(s, st);
  ImGui::TextUnformatted("Contour snap");
  Hint("moves the twin so that its silhouette lies on the image edges, from the working pose (a few mm and "
       "degrees off is fine)");
  RunButton(app, st, "Snap to contours", RegistrationKind::kContourSnap,
            "the result is the cyan ghost; accept it or use it as a start from the bar under the image");
  ImGui::Separator();
  ImGui::TextUnformatted("Observed contours");
  Hint("moves the twin so that its projected outlines fit the contours drawn on this frame (Align > Contours), from "
       "the working pose; as `twinlabel register contours`");
  RunButton(app, st, "Register to contours", RegistrationKind::kObservedContours,
            "the result is the cyan ghost with the contour error before and after; accept it or use it as a start");
  ImGui::Checkbox("with image edges", &st.contour_edges);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("also pull the twin's silhouette onto the image's edges (--edge-weight): helps when the drawn "
                      "contours cover only part of the outline");
  if (st.contour_edges) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    ImGui::SliderFloat("weight", &st.contour_edge_weight, 0.1f, 5.0f, "%.1f");
  }
  StereoSection(app, st);

  ImGui::Separator();
  if (st.busy) {
    ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s running...", RegistrationKindName(st.busy_kind));
    return;
  }
  if (!st.last) return;
  const RegistrationOutcome& r = *st.last;
  ImGui::Text("last: %s, frame %lld, %.0f ms", RegistrationKindName(r.kind), static_cast<long long>(r.frame), r.ms);
  if (!r.status.ok()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.45f, 0.45f, 1));
    ImGui::TextWrapped("%s", r.status.message().c_str());
    ImGui::PopStyleColor();
    return;
  }
  if (!r.doubt.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.6f, 0.2f, 1));
    ImGui::TextWrapped("DOUBTFUL: %s", r.doubt.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::TextWrapped("%s", r.figures.c_str());
  if (r.cam_from_twin)
    ImGui::Text("moved %.2f mm, %.2f deg from the start", TranslationDistance(*r.cam_from_twin, r.start),
                RotationDistance(*r.cam_from_twin, r.start) * 180.0 / M_PI);
}

}  // namespace twinlabel::ui
