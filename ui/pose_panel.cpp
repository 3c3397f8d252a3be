// Pose panel: numeric cam_from_twin (mm, degrees), nudges, reset, copy from neighbouring keyframes, fit, and the
// keyframe's note and surgical phase. Every field edit is one undo step.
#include <imgui.h>

#include <cstring>

#include "session/manipulation.h"
#include "ui/contour_view.h"
#include "ui/panels.h"
#include "ui/twin_view_actions.h"

namespace twinlabel::ui {
namespace {

const char* kPhases = "none\0kidney exposure\0vascular dissection\0tumour identification\0tumour resection\0"
                      "reconstruction\0";

// Applies a field edit: begin when the widget activates, live update, end when it deactivates.
void FieldEdit(AppState& app, bool changed, const Rigid3& pose, const char* label) {
  Session& s = *app.session;
  if (ImGui::IsItemActivated()) s.BeginPoseEdit();
  if (changed) s.UpdatePoseEdit(pose);
  if (ImGui::IsItemDeactivated()) app.Report(s.EndPoseEdit(label));
}

}  // namespace

void DrawPosePanel(AppState& app) {
  if (!app.session) {
    ImGui::TextDisabled("no project");
    return;
  }
  Session& s = *app.session;
  if (!s.has_pose()) {
    ImGui::TextDisabled("no pose (no twin or camera)");
    return;
  }
  const Rigid3 pose = s.pose();
  ImGui::Text("frame %lld: %s", static_cast<long long>(s.frame()), PoseOriginName(s.pose_origin()));
  ImGui::TextDisabled("cam_from_twin (OpenCV camera, mm / deg)");
  float t[3] = {static_cast<float>(pose.translation.x()), static_cast<float>(pose.translation.y()),
                static_cast<float>(pose.translation.z())};
  const Eigen::Vector3d e = EulerDegreesFromRotation(pose.rotation);
  float r[3] = {static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z())};
  bool changed = ImGui::DragFloat3("t (mm)", t, 0.1f, -5000.0f, 5000.0f, "%.2f");
  FieldEdit(app, changed, Rigid3(pose.rotation, Eigen::Vector3d(t[0], t[1], t[2])), "edit translation");
  changed = ImGui::DragFloat3("rot xyz (deg)", r, 0.1f, -360.0f, 360.0f, "%.2f");
  FieldEdit(app, changed, Rigid3(RotationFromEulerDegrees(Eigen::Vector3d(r[0], r[1], r[2])), pose.translation),
            "edit rotation");
  DrawContourErrorSummary(app);  // against the frame's observed contours (Align > Contours)

  ImGuiIO& io = ImGui::GetIO();
  const double scale = ModifierScale(io.KeyShift, io.KeyCtrl);
  const Eigen::Vector3d pivot = s.twin_centroid();
  ImGui::TextDisabled("nudge (Shift fine, Ctrl coarse)");
  struct Nudge { const char* label; Eigen::Vector3d move; Eigen::Vector3d axis; };
  const Nudge nudges[] = {
      {"-x", {-1, 0, 0}, {0, 0, 0}}, {"+x", {1, 0, 0}, {0, 0, 0}}, {"-y", {0, -1, 0}, {0, 0, 0}},
      {"+y", {0, 1, 0}, {0, 0, 0}},  {"-z", {0, 0, -1}, {0, 0, 0}}, {"+z", {0, 0, 1}, {0, 0, 0}},
      {"-rx", {0, 0, 0}, {-1, 0, 0}}, {"+rx", {0, 0, 0}, {1, 0, 0}}, {"-ry", {0, 0, 0}, {0, -1, 0}},
      {"+ry", {0, 0, 0}, {0, 1, 0}},  {"-rz", {0, 0, 0}, {0, 0, -1}}, {"+rz", {0, 0, 0}, {0, 0, 1}},
  };
  for (int i = 0; i < 12; ++i) {
    if (i % 6 != 0) ImGui::SameLine();
    if (ImGui::Button(nudges[i].label, ImVec2(40, 0))) {
      const Nudge& n = nudges[i];
      const Rigid3 out = n.axis.norm() > 0 ? NudgeRotation(pose, n.axis, scale * M_PI / 180.0, pivot)
                                           : NudgeTranslation(pose, scale * n.move);
      app.Report(s.SetPose(out, std::string("nudge ") + n.label));
    }
  }
  ImGui::Spacing();
  if (ImGui::Button("Reset")) {
    // Back to the stored pose of this frame, else a fitted view.
    if (auto stored = s.StoredPose(s.frame())) app.Report(s.SetPose(*stored, "reset pose"));
    else if (s.twin()) app.Report(s.SetPose(FitView(*s.twin(), Rigid3(), s.camera().WithoutDistortion(), 0.5), "reset pose"));
  }
  ImGui::SameLine();
  if (ImGui::Button("Fit twin") && s.twin()) FitTwinInView(app);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("centre all visible structures at half the image, keeping the rotation (Shift+F); "
                      "anatomical views: View menu, Shift+1..6");
  const auto prev = s.PrevKeyframe(s.frame()), next = s.NextKeyframe(s.frame());
  ImGui::BeginDisabled(!prev);
  if (ImGui::Button("Copy prev keyframe") && prev)
    app.Report(s.SetPose(s.keyframes().at(*prev).cam_from_twin, "copy pose of keyframe " + std::to_string(*prev)));
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!next);
  if (ImGui::Button("Copy next keyframe") && next)
    app.Report(s.SetPose(s.keyframes().at(*next).cam_from_twin, "copy pose of keyframe " + std::to_string(*next)));
  ImGui::EndDisabled();
  const auto tracked = s.frame_poses().find(s.frame());
  const bool has_tracked = tracked != s.frame_poses().end();
  ImGui::BeginDisabled(!has_tracked);
  if (ImGui::Button("Copy stored pose of this frame") && has_tracked)
    app.Report(s.SetPose(tracked->second.cam_from_twin,
                         "copy " + std::string(PoseSourceName(tracked->second.source)) + " pose of frame " +
                             std::to_string(s.frame())));
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip(has_tracked ? "the tracked / interpolated / registered pose stored for this frame"
                                  : "no tracked or registered pose is stored for this frame");

  ImGui::Separator();
  auto kf = s.keyframes().find(s.frame());
  if (kf == s.keyframes().end()) {
    if (ImGui::Button("Set keyframe here (K)")) app.Report(s.ToggleKeyframe());
  } else {
    ImGui::Text("keyframe by %s", kf->second.author.c_str());
    ImGui::TextDisabled("modified %s", kf->second.modified_at.c_str());
    static char note[256];
    static int64_t note_frame = -1;
    if (note_frame != s.frame()) {
      std::strncpy(note, kf->second.note.c_str(), sizeof(note) - 1);
      note[sizeof(note) - 1] = 0;
      note_frame = s.frame();
    }
    int phase = static_cast<int>(kf->second.phase);
    ImGui::InputText("note", note, sizeof(note));
    const bool note_done = ImGui::IsItemDeactivatedAfterEdit();
    const bool phase_changed = ImGui::Combo("phase", &phase, kPhases);
    if (note_done || phase_changed)
      app.Report(s.EditKeyframeInfo(note, static_cast<SurgicalPhase>(phase)));
    if (ImGui::Button("Remove keyframe (K)")) app.Report(s.ToggleKeyframe());
  }
  ImGui::Separator();
  ImGui::BeginDisabled(!s.history().CanUndo());
  if (ImGui::Button("Undo")) app.Report(s.Undo());
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!s.history().CanRedo());
  if (ImGui::Button("Redo")) app.Report(s.Redo());
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::TextDisabled("%s", s.history().UndoLabel().c_str());
}

}  // namespace twinlabel::ui
