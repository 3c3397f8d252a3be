// Landmark mode: pairs of a twin surface point and its image position; with >= 4 pairs the PnP solver of
// tracking/pnp_pose.h (RANSAC + LM refinement, seeded by the working pose) proposes a pose; residuals per pair.
#include <imgui.h>

#include "tracking/pnp_pose.h"
#include "ui/panels.h"

namespace twinlabel::ui {

void DrawLandmarkPanel(AppState& app) {
  LandmarkState& lm = app.landmarks;
  if (ImGui::Checkbox("Landmark mode (L)", &lm.active) && lm.active) lm.message = "click a point on the twin";
  if (!app.session || !app.session->twin()) {
    ImGui::TextDisabled("no twin loaded");
    return;
  }
  Session& s = *app.session;
  ImGui::TextWrapped("Click a twin point, then where it is in the image. Four or more pairs give a pose.");
  if (!lm.message.empty()) ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", lm.message.c_str());
  int remove = -1;
  if (ImGui::BeginTable("##pairs", 4, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp)) {
    ImGui::TableSetupColumn("#");
    ImGui::TableSetupColumn("twin (mm)");
    ImGui::TableSetupColumn("image (px) / residual");
    ImGui::TableSetupColumn("");
    ImGui::TableHeadersRow();
    for (size_t i = 0; i < lm.pairs.size(); ++i) {
      const LandmarkPair& p = lm.pairs[i];
      ImGui::PushID(static_cast<int>(i));
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      ImGui::Text("%zu", i + 1);
      ImGui::TableSetColumnIndex(1);
      ImGui::Text("%.1f %.1f %.1f", p.point_in_twin.x(), p.point_in_twin.y(), p.point_in_twin.z());
      ImGui::TableSetColumnIndex(2);
      if (!p.has_pixel) ImGui::TextDisabled("(click the image)");
      else if (i < lm.residuals_px.size()) ImGui::Text("%.1f %.1f  %.2f px", p.pixel.x(), p.pixel.y(), lm.residuals_px[i]);
      else ImGui::Text("%.1f %.1f", p.pixel.x(), p.pixel.y());
      ImGui::TableSetColumnIndex(3);
      if (ImGui::SmallButton("x")) remove = static_cast<int>(i);
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  if (remove >= 0) {
    lm.pairs.erase(lm.pairs.begin() + remove);
    lm.solved.reset();
    lm.residuals_px.clear();
  }
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (const LandmarkPair& p : lm.pairs)
    if (p.has_pixel) {
      points.push_back(p.point_in_twin);
      pixels.push_back(p.pixel);
    }
  ImGui::BeginDisabled(points.size() < 4);
  if (ImGui::Button("Solve (PnP)")) {
    PnpOptions options;
    options.min_inliers = 4;
    options.ransac_threshold_px = 8.0;
    options.prior_inlier_fraction_to_skip_ransac = 0.0;
    auto result = SolvePnpPose(points, pixels, s.camera().K(), s.pose(), options);
    if (result.ok()) {
      lm.solved = result->cam_from_twin;
      lm.residuals_px = result->errors_px;
      lm.inliers = static_cast<int>(result->inliers.size());
      lm.message = "solved: " + std::to_string(lm.inliers) + " inliers, median " +
                   std::to_string(result->median_reprojection_px).substr(0, 5) + " px";
    } else {
      lm.solved.reset();
      lm.message = result.status().message();
    }
  }
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!lm.solved);
  if (ImGui::Button("Apply pose") && lm.solved) app.Report(s.SetPose(*lm.solved, "landmark pose"));
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Clear")) {
    const bool active = lm.active;
    lm = LandmarkState();
    lm.active = active;
  }
}

}  // namespace twinlabel::ui
