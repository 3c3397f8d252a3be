// The Landmarks tab: pairs of a twin point and its image side picked in the viewport (landmark mode, L), solved as
// soon as there are enough into the pose preview's cyan ghost (accept it as a keyframe or use it as a start from
// the bar under the image). 2D-3D pairs (image pixels) go through PnP; on a stereo sequence 3D-3D pairs (points of
// the Register tab's stereo cloud) through Kabsch. The work and the figures are in session/landmark_registration_view.h;
// this file draws.
#include <imgui.h>

#include <cmath>

#include "session/registration_preview.h"
#include "session/residual_colors.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

ImVec4 ResidualImColor(double residual, LandmarkMode mode) {
  const Eigen::Vector3f c = ResidualColor(residual, LandmarkResidualScale(mode));
  return ImVec4(c.x(), c.y(), c.z(), 1);
}

void Hint(const char* text) {
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", text);
  ImGui::PopStyleColor();
}

void ModeChooser(AppState& app, LandmarkState& lm) {
  int mode = lm.mode == LandmarkMode::kPoint ? 1 : 0;
  bool changed = ImGui::RadioButton("2D-3D (PnP)", &mode, 0);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("twin point <-> image pixel; 4 pairs or more");
  ImGui::SameLine();
  ImGui::BeginDisabled(!lm.has_stereo);
  changed |= ImGui::RadioButton("3D-3D (Kabsch)", &mode, 1);
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("%s", lm.has_stereo ? "twin point <-> stereo cloud point (mm); 3 pairs or more"
                                          : lm.stereo_why.c_str());
  if (changed) {
    const Status s = SetLandmarkMode(lm, mode == 1 ? LandmarkMode::kPoint : LandmarkMode::kPixel);
    if (!s.ok()) lm.message = s.message();
    RefreshLandmarkPreview(app.preview, lm);
  }
  if (!lm.has_stereo) Hint(("3D-3D unavailable: " + lm.stereo_why).c_str());
}

// Where the 3D-3D clicks land: the Register tab's cloud of this frame, or what to do to get one (returned, so that
// the same refusal of the last click is not shown twice).
std::string CloudStatus(const AppState& app, const Session& s) {
  const FrameCloud* cloud = app.stereo_cloud.get();
  if (cloud && cloud->sequence_id == s.sequence().id && cloud->frame == s.frame()) {
    Hint(("stereo cloud of this frame: " + std::to_string(cloud->points.size()) + " points (violet dots)").c_str());
    return "";
  }
  const auto refusal = PickCloudPoint(cloud, s.sequence().id, s.frame(), s.camera().K(), Eigen::Vector2d::Zero());
  const std::string why = refusal.ok() ? "" : refusal.status().message();
  ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.6f, 0.4f, 1));
  ImGui::TextWrapped("%s", why.c_str());
  ImGui::PopStyleColor();
  return why;
}

void PairTable(AppState& app, LandmarkState& lm, Session& s) {
  const LandmarkSolution* sol = lm.solution ? &*lm.solution : nullptr;
  const char* residual_header = lm.mode == LandmarkMode::kPoint ? "res. mm" : "res. px";
  int remove = -1;
  if (ImGui::BeginTable("##pairs", 5, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp)) {
    ImGui::TableSetupColumn("#");
    ImGui::TableSetupColumn("twin (mm)");
    ImGui::TableSetupColumn(lm.mode == LandmarkMode::kPoint ? "cloud (mm)" : "image (px)");
    ImGui::TableSetupColumn(residual_header);
    ImGui::TableSetupColumn("");
    ImGui::TableHeadersRow();
    for (size_t i = 0; i < lm.pairs.size(); ++i) {
      const LandmarkPair& p = lm.pairs[i];
      ImGui::PushID(static_cast<int>(i));
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      ImGui::Text("%zu", i + 1);
      ImGui::TableSetColumnIndex(1);
      ImGui::Text("%.0f %.0f %.0f", p.point_in_twin.x(), p.point_in_twin.y(), p.point_in_twin.z());
      ImGui::TableSetColumnIndex(2);
      if (!p.has_pixel) ImGui::TextDisabled(lm.mode == LandmarkMode::kPoint ? "(click the cloud)" : "(click the image)");
      else if (lm.mode == LandmarkMode::kPoint)
        ImGui::Text("%.0f %.0f %.0f", p.point_in_cam.x(), p.point_in_cam.y(), p.point_in_cam.z());
      else ImGui::Text("%.0f %.0f", p.pixel.x(), p.pixel.y());
      ImGui::TableSetColumnIndex(3);
      if (sol && i < sol->residuals.size() && std::isfinite(sol->residuals[i]))
        ImGui::TextColored(ResidualImColor(sol->residuals[i], lm.mode), "%.2f", sol->residuals[i]);
      else ImGui::TextDisabled("-");
      ImGui::TableSetColumnIndex(4);
      if (ImGui::SmallButton("x")) remove = static_cast<int>(i);
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  if (remove >= 0) {
    RemoveLandmarkPair(lm, s, static_cast<size_t>(remove));
    RefreshLandmarkPreview(app.preview, lm);
  }
}

void Figures(const LandmarkSolution& sol) {
  const char* unit = LandmarkResidualUnit(sol.mode);
  ImGui::TextWrapped("%s %.2f %s, max %.2f %s over %d pairs", sol.mode == LandmarkMode::kPoint ? "FRE" : "RMS reprojection",
              sol.rms, unit, sol.max_residual, unit, sol.pairs);
  if (!sol.label) {
    Hint("the frame has no keyframe or tracked pose: no TRE or vertex error to show");
    return;
  }
  ImGui::Text("against the frame's label (%s):", sol.label_source.c_str());
  ImGui::TextWrapped("  TRE %.2f mm (max %.2f), targets %.1f px (max %.1f)", sol.tre_mean_mm, sol.tre_max_mm,
                     sol.target_reprojection_mean_px, sol.target_reprojection_max_px);
  ImGui::Text("  mean mesh-vertex error %.2f mm", sol.mesh_vertex_error_mm);
  if (sol.targets.empty()) return;
  if (ImGui::BeginTable("##targets", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp)) {
    ImGui::TableSetupColumn("target (centroid)");
    ImGui::TableSetupColumn("TRE mm");
    ImGui::TableSetupColumn("px");
    ImGui::TableHeadersRow();
    for (const LandmarkTargetError& t : sol.targets) {
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      ImGui::TextUnformatted(t.name.c_str());
      ImGui::TableSetColumnIndex(1);
      ImGui::Text("%.2f", t.tre_mm);
      ImGui::TableSetColumnIndex(2);
      if (std::isfinite(t.reprojection_px)) ImGui::Text("%.1f", t.reprojection_px);
      else ImGui::TextDisabled("behind");
    }
    ImGui::EndTable();
  }
}

}  // namespace

void DrawLandmarkPanel(AppState& app) {
  LandmarkState& lm = app.landmarks;
  if (ImGui::Checkbox("Landmark mode (L)", &lm.active) && lm.active) lm.message = "click a point on the twin";
  if (!app.session || !app.session->twin()) {
    ImGui::TextDisabled("no twin loaded");
    return;
  }
  Session& s = *app.session;
  RefreshLandmarkStereo(lm, s);
  if (RefreshLandmarkLabel(lm, s) && lm.solution)
    lm.message = lm.solution->label ? "the frame's label changed (now " + lm.solution->label_source + ")"
                                    : "the frame has no label any more";
  ModeChooser(app, lm);
  std::string cloud_refusal;
  if (lm.mode == LandmarkMode::kPoint) {
    Hint("Click a twin point, then the same point on the stereo cloud (the nearest cloud point within 4 px). "
         "Three or more pairs give a pose (Kabsch).");
    cloud_refusal = CloudStatus(app, s);
  } else {
    Hint("Click a twin point, then where it is in the image. Four or more pairs give a pose (PnP).");
  }
  if (!lm.message.empty() && lm.message != cloud_refusal) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.85f, 0.4f, 1));
    ImGui::TextWrapped("%s", lm.message.c_str());
    ImGui::PopStyleColor();
  }

  const bool other_frame = !lm.pairs.empty() && (lm.sequence_id != s.sequence().id || lm.frame != s.frame());
  if (other_frame) {
    ImGui::TextColored(ImVec4(1, 0.6f, 0.4f, 1), "these pairs were picked on frame %lld",
                       static_cast<long long>(lm.frame));
    if (lm.sequence_id == s.sequence().id && ImGui::Button("Go to their frame")) GoToFrame(app, lm.frame);
  }
  PairTable(app, lm, s);
  if (!lm.solve_error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.45f, 0.45f, 1));
    ImGui::TextWrapped("%s", lm.solve_error.c_str());
    ImGui::PopStyleColor();
  }
  if (lm.solution) {
    ImGui::Separator();
    Figures(*lm.solution);
    const bool shown = app.preview.active && app.preview.owner == kLandmarkOwner &&
                       app.preview.serial > 0 && app.preview.frame == lm.solution->frame;
    ImGui::BeginDisabled(shown);
    if (ImGui::Button("Show as preview")) RefreshLandmarkPreview(app.preview, lm);
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip("%s", shown ? "the cyan ghost is this pose: accept it or use it as a start from the bar "
                                      "under the image"
                                    : "show the proposed pose again as the cyan ghost");
    ImGui::SameLine();
    if (ImGui::Button("Drop worst pair") && RemoveWorstLandmarkPair(lm, s)) {
      RefreshLandmarkPreview(app.preview, lm);
      lm.message = lm.solution ? "dropped the pair with the largest residual" : "dropped the worst pair: too few left";
    }
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("remove the pair with the largest residual (reddest): a misplaced click or, on the stereo "
                        "cloud, a patch of wrong depth");
  }
  if (ImGui::Button("Clear pairs")) {
    ClearLandmarkPairs(lm);
    RefreshLandmarkPreview(app.preview, lm);
    lm.message = lm.active ? "click a point on the twin" : "";
  }
}

}  // namespace twinlabel::ui
