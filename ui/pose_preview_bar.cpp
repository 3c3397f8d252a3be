#include "ui/pose_preview_bar.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "ui/panels.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

// The ghost's colour: a cyan that none of the twin's default structure colours uses.
const Eigen::Vector3f kGhostColor(0.25f, 1.0f, 0.95f);

}  // namespace

void DrawPosePreviewGhost(AppState& app, ImDrawList* draw_list, const ImVec2& p0, const ImVec2& p1,
                          const CameraModel& pinhole) {
  if (!app.session || !app.session->twin() || !app.renderer || !PosePreviewApplies(app.preview, *app.session))
    return;
  // Re-rendered only when the preview, the image size, the structures shown or the twin changed.
  static uint64_t rendered_serial = 0;
  static int rendered_width = 0;
  static size_t rendered_triangles = 0;
  static std::vector<bool> rendered_visible;
  std::vector<bool> visible;
  for (const StructureStyle& st : app.styles) visible.push_back(st.visible);
  const int contour_px = std::max(2, app.view.contour_px);
  if (rendered_serial != app.preview.serial || rendered_width != pinhole.width ||
      app.renderer->width(kPosePreviewSlot) != pinhole.width || rendered_triangles != app.renderer->NumTriangles() ||
      rendered_visible != visible) {
    TwinRenderOptions options;
    options.mode = RenderMode::kSilhouette;
    options.contour_px = contour_px;
    for (const StructureStyle& st : app.styles) options.styles.push_back({kGhostColor, 1.0f, st.visible});
    app.renderer->Render(pinhole, app.preview.cam_from_twin, options, kPosePreviewSlot);
    rendered_serial = app.preview.serial;
    rendered_width = pinhole.width;
    rendered_triangles = app.renderer->NumTriangles();
    rendered_visible = visible;
  }
  if (!app.renderer->texture(kPosePreviewSlot)) return;
  draw_list->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(app.renderer->texture(kPosePreviewSlot))),
                      p0, p1, ImVec2(0, 0), ImVec2(1, 1), IM_COL32(255, 255, 255, 255));
}

namespace {

int Lines(const std::string& text) {
  if (text.empty()) return 0;
  int n = 1;
  for (char c : text) n += c == '\n';
  return n;
}

}  // namespace

float PosePreviewBarHeight(const AppState& app) {
  if (!app.session || !app.preview.active) return 0;
  const PosePreview& preview = app.preview;
  const int lines = 1 + (preview.doubt.empty() ? 0 : 1) + Lines(preview.figures) +
                    (PosePreviewApplies(preview, *app.session) && app.session->has_pose() ? 1 : 0);
  const ImGuiStyle& style = ImGui::GetStyle();
  return lines * ImGui::GetTextLineHeightWithSpacing() + ImGui::GetFrameHeight() + 2 * style.WindowPadding.y + 2;
}

void DrawPosePreviewBar(AppState& app) {
  const float height = PosePreviewBarHeight(app);
  if (height <= 0) return;
  Session& s = *app.session;
  PosePreview& preview = app.preview;
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(6, 4));
  const bool open = ImGui::BeginChild("##pose_preview_bar", ImVec2(0, height), true,
                                      ImGuiWindowFlags_NoScrollbar);
  ImGui::PopStyleVar();
  if (!open) {
    ImGui::EndChild();
    return;
  }
  app.layout_report.preview_bar = CurrentWindowRect();
  const bool applies = PosePreviewApplies(preview, s);
  ImGui::TextColored(ImVec4(kGhostColor.x(), kGhostColor.y(), kGhostColor.z(), 1), "ghost: %s preview",
                     preview.owner.c_str());
  ImGui::SameLine();
  ImGui::TextDisabled("frame %lld", static_cast<long long>(preview.frame));
  const ImVec4 kDoubtColor(1.0f, 0.6f, 0.2f, 1.0f);
  if (!preview.doubt.empty()) ImGui::TextColored(kDoubtColor, "DOUBTFUL: %s", preview.doubt.c_str());
  if (!preview.figures.empty()) ImGui::TextUnformatted(preview.figures.c_str());
  if (applies && s.has_pose()) {
    ImGui::Text("to the working pose: %.2f mm, %.2f deg", TranslationDistance(preview.cam_from_twin, s.pose()),
                RotationDistance(preview.cam_from_twin, s.pose()) * 180.0 / M_PI);
  }
  if (applies) {
    const bool is_keyframe = s.keyframes().count(s.frame()) > 0;
    const bool doubtful = !preview.doubt.empty();
    if (doubtful && preview.doubt_confirmed) {
      ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.75f, 0.38f, 0.1f, 1.0f));
      const bool clicked = ImGui::Button("Confirm: store the doubtful pose");
      ImGui::PopStyleColor();
      if (clicked && app.Report(AcceptPosePreviewAsKeyframe(preview, s))) {
        app.overlay_dirty = true;
        app.Flash(std::string("doubtful pose stored as a keyframe (") + PoseSourceName(preview.provenance) + ")");
      }
    } else if (ImGui::Button(doubtful ? (is_keyframe ? "Accept into keyframe..." : "Accept as keyframe...")
                                      : (is_keyframe ? "Accept into keyframe" : "Accept as keyframe"))) {
      if (doubtful) {
        ConfirmPosePreviewDoubt(preview);
        app.Flash("the proposal is doubtful: click Confirm to store it anyway", 4.0);
      } else if (app.Report(AcceptPosePreviewAsKeyframe(preview, s))) {
        app.overlay_dirty = true;
        app.Flash(std::string("keyframe stored as ") + PoseSourceName(preview.provenance));
      }
    }
    if (ImGui::IsItemHovered() && doubtful)
      ImGui::SetTooltip("doubtful (%s): store it as the keyframe of frame %lld only after a second look",
                        preview.doubt.c_str(), static_cast<long long>(preview.frame));
    else if (ImGui::IsItemHovered())
      ImGui::SetTooltip("store this pose as the keyframe of frame %lld, provenance %s (undoable)",
                        static_cast<long long>(preview.frame), PoseSourceName(preview.provenance));
    ImGui::SameLine();
    if (ImGui::Button("Use as start")) {
      if (app.Report(UsePosePreviewAsStart(preview, s))) app.overlay_dirty = true;
    }
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("make it the working pose and go on aligning by hand (undoable)");
  } else {
    if (preview.sequence_id == s.sequence().id &&
        ImGui::Button(("Go to frame " + std::to_string(preview.frame)).c_str()))
      GoToFrame(app, preview.frame);
  }
  ImGui::SameLine();
  if (ImGui::Button("Discard")) ClearPosePreview(preview);
  ImGui::EndChild();
}

}  // namespace twinlabel::ui
