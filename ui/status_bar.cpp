// Status bar: frame, time, provenance and quality of the current pose, flash messages, and (at the right end) the
// UI and decode speed. One line inside its child window; the layout gives it the height of a framed line.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ui/panels.h"
#include "ui/provenance_colors.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {

void DrawStatusBar(AppState& app) {
  ImGui::SetCursorPos(ImVec2(6, 3));
  char speed[96];
  std::snprintf(speed, sizeof speed, "%.0f fps  %.1f ms  decode %.1f ms%s", app.ui_fps, app.frame_ms,
                app.last_decode_ms, app.showing_proxy ? "  (scrub proxy)" : "");
  if (!app.session) {
    ImGui::TextUnformatted("no project");
    app.layout_report.status_text = LastItemRect();
  } else {
    Session& s = *app.session;
    const int64_t f = s.frame();
    ImGui::Text("frame %s   %s", FormatFrameOf(f, s.frame_count()).c_str(), FormatTime(f / s.fps()).c_str());
    app.layout_report.status_text = LastItemRect();
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("0-based frame index / last frame, and the frame's time");
    ImGui::SameLine(0, 20);
    if (auto k = s.keyframes().find(f); k != s.keyframes().end()) {
      ImGui::TextColored(ImColor(kKeyframeColor), "keyframe (%s, %s)", PoseSourceName(k->second.source),
                         k->second.author.c_str());
    } else if (auto p = s.frame_poses().find(f); p != s.frame_poses().end()) {
      ImGui::TextColored(ImColor(ProvenanceColor(p->second.source)), "%s", PoseSourceName(p->second.source));
      const PoseQuality& q = p->second.quality;
      if (!std::isnan(q.confidence)) { ImGui::SameLine(0, 12); ImGui::Text("conf %.2f", q.confidence); }
      if (!std::isnan(q.reprojection_px)) { ImGui::SameLine(0, 8); ImGui::Text("reproj %.2f px", q.reprojection_px); }
      if (q.inliers >= 0) { ImGui::SameLine(0, 8); ImGui::Text("inliers %lld", static_cast<long long>(q.inliers)); }
    } else {
      ImGui::TextDisabled("%s", PoseOriginName(s.pose_origin()));
    }
    if (s.store().read_only()) {
      ImGui::SameLine(0, 20);
      ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "READ-ONLY: %s", s.store().read_only_reason().c_str());
    }
  }
  if (app.now_s < app.flash_until_s) {
    ImGui::SameLine(0, 30);
    ImGui::TextColored(ImVec4(1.0f, 0.9f, 0.4f, 1.0f), "%s", app.flash.c_str());
  }
  // The speed at the right end when there is room, else after the rest.
  const float speed_w = ImGui::CalcTextSize(speed).x;
  ImGui::SameLine();
  const float right = ImGui::GetWindowWidth() - speed_w - 8;
  if (ImGui::GetCursorPosX() + 20 < right) ImGui::SameLine(right);
  else ImGui::SameLine(0, 20);
  ImGui::TextDisabled("%s", speed);
}

}  // namespace twinlabel::ui
