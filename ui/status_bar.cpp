// Status bar: frame, time, provenance and quality of the current pose, UI and decode speed, flash messages.
#include <imgui.h>

#include <cmath>

#include "ui/panels.h"
#include "ui/provenance_colors.h"

namespace twinlabel::ui {

void DrawStatusBar(AppState& app) {
  ImGui::SetCursorPos(ImVec2(6, 2));
  if (!app.session) {
    ImGui::Text("no project   |   %.0f fps", app.ui_fps);
  } else {
    Session& s = *app.session;
    const int64_t f = s.frame();
    ImGui::Text("frame %lld / %lld   %s", static_cast<long long>(f), static_cast<long long>(s.frame_count()),
                FormatTime(f / s.fps()).c_str());
    ImGui::SameLine(0, 20);
    if (auto k = s.keyframes().find(f); k != s.keyframes().end()) {
      ImGui::TextColored(ImColor(kKeyframeColor), "keyframe (%s, %s)", PoseSourceName(k->second.source),
                         k->second.author.c_str());
    } else if (auto p = s.frame_poses().find(f); p != s.frame_poses().end()) {
      ImGui::TextColored(ImColor(ProvenanceColor(p->second.source)), "%s", PoseSourceName(p->second.source));
      const PoseQuality& q = p->second.quality;
      ImGui::SameLine(0, 12);
      if (!std::isnan(q.confidence)) { ImGui::Text("conf %.2f", q.confidence); ImGui::SameLine(0, 8); }
      if (!std::isnan(q.reprojection_px)) { ImGui::Text("reproj %.2f px", q.reprojection_px); ImGui::SameLine(0, 8); }
      if (q.inliers >= 0) ImGui::Text("inliers %lld", static_cast<long long>(q.inliers));
      else ImGui::Text(" ");
    } else {
      ImGui::TextDisabled("%s", PoseOriginName(s.pose_origin()));
    }
    ImGui::SameLine(0, 20);
    ImGui::Text("| %.0f fps  %.1f ms  decode %.1f ms%s", app.ui_fps, app.frame_ms, app.last_decode_ms,
                app.showing_proxy ? "  (scrub proxy)" : "");
    if (s.store().read_only()) {
      ImGui::SameLine(0, 20);
      ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "READ-ONLY: %s", s.store().read_only_reason().c_str());
    }
  }
  if (app.now_s < app.flash_until_s) {
    ImGui::SameLine(0, 30);
    ImGui::TextColored(ImVec4(1.0f, 0.9f, 0.4f, 1.0f), "%s", app.flash.c_str());
  }
}

}  // namespace twinlabel::ui
