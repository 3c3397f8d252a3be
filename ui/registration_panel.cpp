// The Register tab: registrations of the twin at the current frame, each run off the UI thread and shown as the
// pose preview's cyan ghost (ui/pose_preview.h: Accept as keyframe / Use as start / Discard under the image).
// Contour snap works on any sequence; on a stereo sequence (a right view in the project) the stereo cloud inside
// the twin's projected region is reconstructed (drawn as points over the image), then registered from the working
// pose (ICP) or without any pose (global: FPFH + RANSAC + ICP). The work is in ui/registration_preview.h.
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "ui/panels.h"
#include "ui/registration_preview.h"

namespace twinlabel::ui {
namespace {

struct PanelState {
  std::future<RegistrationOutcome> running;
  bool busy = false;
  RegistrationKind busy_kind = RegistrationKind::kContourSnap;
  std::optional<RegistrationOutcome> last;   // the last finished run (figures, message)
  std::shared_ptr<const FrameCloud> cloud;   // the last stereo cloud
  bool show_points = true;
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
  if (!st.busy || st.running.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  st.busy = false;
  RegistrationOutcome r = st.running.get();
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
                        r.figures + time);
    }
  }
  st.last = std::move(r);
}

// A button that is disabled with a reason (shown as its tooltip) or runs `kind`.
void RunButton(AppState& app, PanelState& st, const char* label, RegistrationKind kind, const char* what) {
  Session& s = *app.session;
  const RegistrationInputs in = MakeRegistrationInputs(s, kind, st.stereo, st.cloud);
  std::string why = RegistrationRefusal(in);
  if (why.empty() && st.busy) why = std::string("busy: ") + RegistrationKindName(st.busy_kind) + " is running";
  if (why.empty() && kind != RegistrationKind::kStereoCloud && kind != RegistrationKind::kGlobal && !s.has_pose())
    why = "no working pose to start from";
  ImGui::BeginDisabled(!why.empty());
  if (ImGui::Button(label)) {
    st.busy = true;
    st.busy_kind = kind;
    st.running = StartRegistration(in);
  }
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("%s", why.empty() ? what : why.c_str());
}

// The cloud's points over the viewport's image (a subsample, coloured near = warm, far = cool).
void DrawCloudPoints(AppState& app, const FrameCloud& cloud) {
  const ViewState& v = app.view;
  if (v.canvas_w <= 0 || cloud.points.empty()) return;
  const CameraModel& cam = app.session->camera();
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  dl->PushClipRect(ImVec2(v.canvas_x, v.canvas_y), ImVec2(v.canvas_x + v.canvas_w, v.canvas_y + v.canvas_h), true);
  const size_t step = std::max<size_t>(1, cloud.points.size() / 6000);
  const double span = std::max(1e-6, cloud.depth_max - cloud.depth_min);
  const float r = std::clamp(v.zoom * 0.8f, 1.0f, 3.0f);
  for (size_t i = 0; i < cloud.points.size(); i += step) {
    const Eigen::Vector3d& p = cloud.points[i];
    const Eigen::Vector2d px = v.undistort ? cam.ProjectPinhole(p) : cam.Project(p);
    if (!px.allFinite()) continue;
    const float t = static_cast<float>(std::clamp((p.z() - cloud.depth_min) / span, 0.0, 1.0));
    const ImU32 color = IM_COL32(static_cast<int>(255 * (1 - t)), static_cast<int>(90 + 120 * t), 255 * t, 220);
    dl->AddCircleFilled(ImVec2(v.canvas_x + v.pan_x + static_cast<float>((px.x() + 0.5) * v.zoom),
                               v.canvas_y + v.pan_y + static_cast<float>((px.y() + 0.5) * v.zoom)),
                        r, color, 4);
  }
  dl->PopClipRect();
}

void Hint(const char* text) {
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", text);
  ImGui::PopStyleColor();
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
            "SGBM point cloud of this frame's stereo pair inside the twin's projected region (working pose, dilated)");
  const bool cloud_here = st.cloud && st.cloud->sequence_id == s.sequence().id && st.cloud->frame == s.frame();
  if (st.cloud) {
    ImGui::SameLine();
    ImGui::Checkbox("points", &st.show_points);
    if (cloud_here) {
      ImGui::Text("%zu points, depth %.0f-%.0f mm", st.cloud->points.size(), st.cloud->depth_min, st.cloud->depth_max);
      ImGui::TextDisabled("%d px region, %d outliers removed, %.0f ms", st.cloud->mask_pixels,
                          st.cloud->removed_outliers, st.cloud->ms);
      if (st.show_points) DrawCloudPoints(app, *st.cloud);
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
            "no initial pose: FPFH features + RANSAC of the twin onto the cloud, then ICP (registered_icp); on a narrow-"
            "baseline cloud it can land far off: check the ghost");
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
  ImGui::TextWrapped("%s", r.figures.c_str());
  if (r.cam_from_twin)
    ImGui::Text("moved %.2f mm, %.2f deg from the start", TranslationDistance(*r.cam_from_twin, r.start),
                RotationDistance(*r.cam_from_twin, r.start) * 180.0 / M_PI);
}

}  // namespace twinlabel::ui
