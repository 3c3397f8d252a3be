// Timeline: transport buttons, frame/time fields, and a zoomable bar with the provenance coverage, keyframe
// markers and the scrubber. Wheel over the bar zooms about the cursor; drag scrubs.
#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "ui/panels.h"
#include "ui/provenance_colors.h"

namespace twinlabel::ui {
namespace {

void Transport(AppState& app) {
  Session& s = *app.session;
  const int64_t n = s.frame_count();
  const int64_t f = s.frame();
  if (ImGui::Button("|<")) GoToFrame(app, 0);
  ImGui::SameLine();
  if (ImGui::Button("<K")) if (auto k = s.PrevKeyframe(f)) GoToFrame(app, *k);
  ImGui::SameLine();
  if (ImGui::Button("-10")) GoToFrame(app, f - 10);
  ImGui::SameLine();
  if (ImGui::Button("-1")) GoToFrame(app, f - 1);
  ImGui::SameLine();
  if (ImGui::Button(app.timeline.playing ? "Pause" : "Play ", ImVec2(52, 0))) {
    app.timeline.playing = !app.timeline.playing;
    app.timeline.play_clock_s = 0;
  }
  ImGui::SameLine();
  if (ImGui::Button("+1")) GoToFrame(app, f + 1);
  ImGui::SameLine();
  if (ImGui::Button("+10")) GoToFrame(app, f + 10);
  ImGui::SameLine();
  if (ImGui::Button("K>")) if (auto k = s.NextKeyframe(f)) GoToFrame(app, *k);
  ImGui::SameLine();
  if (ImGui::Button("<G")) if (auto g = s.PrevGap(f)) GoToFrame(app, *g);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("previous tracking gap (Shift+G)");
  ImGui::SameLine();
  if (ImGui::Button("G>")) if (auto g = s.NextGap(f)) GoToFrame(app, *g);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("next tracking gap: frames left without a pose (G)");
  ImGui::SameLine();
  if (ImGui::Button(">|")) GoToFrame(app, n - 1);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  int frame = static_cast<int>(f);
  if (ImGui::InputInt("##frame", &frame, 0, 0, ImGuiInputTextFlags_EnterReturnsTrue)) GoToFrame(app, frame);
  ImGui::SameLine();
  const double fps = s.fps();
  ImGui::Text(" / %lld   %s / %s   %.2f fps", static_cast<long long>(std::max<int64_t>(n - 1, 0)),
              FormatTime(f / fps).c_str(), FormatTime(n / fps).c_str(), fps);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("0-based frame index / last frame, time / duration (Ctrl+G: go to a frame or time)");
  ImGui::SameLine();
  const bool key = s.keyframes().count(f) > 0;
  if (ImGui::Button(key ? "Remove keyframe (K)" : "Set keyframe (K)")) app.Report(s.ToggleKeyframe());
  ImGui::SameLine();
  if (ImGui::Button("Legend")) app.show_legend = !app.show_legend;
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("what the timeline's colours mean");
}

}  // namespace

void DrawTimelinePanel(AppState& app) {
  if (!app.session) {
    ImGui::TextDisabled("timeline: no project");
    return;
  }
  Session& s = *app.session;
  Transport(app);
  const int64_t n = std::max<int64_t>(s.frame_count(), 1);
  TimelineState& t = app.timeline;
  if (t.view_last < 0 || t.view_last >= n) { t.view_first = 0; t.view_last = n - 1; }
  t.view_first = std::clamp<int64_t>(t.view_first, 0, n - 1);
  t.view_last = std::clamp<int64_t>(t.view_last, t.view_first, n - 1);

  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = std::max(ImGui::GetContentRegionAvail().x, 50.0f);
  const float ruler_h = 14, coverage_h = 12, marker_h = 14;
  const float height = ruler_h + coverage_h + marker_h + 4;
  ImGui::InvisibleButton("##timeline", ImVec2(width, height));
  const bool hovered = ImGui::IsItemHovered(), active = ImGui::IsItemActive();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const double span = static_cast<double>(t.view_last - t.view_first + 1);
  auto x_of = [&](double frame) { return origin.x + static_cast<float>((frame - t.view_first) / span * width); };
  auto frame_of = [&](float x) {
    return static_cast<int64_t>(std::floor(t.view_first + (x - origin.x) / width * span));
  };

  dl->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height), IM_COL32(30, 30, 34, 255));
  // Ruler ticks every power-of-ten-ish step.
  const double target_px = 70.0;
  double step = 1;
  const double kMultipliers[3] = {2.0, 2.5, 2.0};  // 1, 2, 5, 10, 20, 50 ...
  for (int i = 0; step / span * width < target_px && i < 60; ++i) step *= kMultipliers[i % 3];
  for (double fr = std::ceil(t.view_first / step) * step; fr <= t.view_last; fr += step) {
    const float x = x_of(fr);
    dl->AddLine(ImVec2(x, origin.y), ImVec2(x, origin.y + 5), IM_COL32(150, 150, 150, 255));
    dl->AddText(ImVec2(x + 2, origin.y), IM_COL32(150, 150, 150, 255), std::to_string(static_cast<int64_t>(fr)).c_str());
  }
  // Coverage: one column per screen pixel coloured by the provenance of the first posed frame in it.
  const float cov_y0 = origin.y + ruler_h, cov_y1 = cov_y0 + coverage_h;
  dl->AddRectFilled(ImVec2(origin.x, cov_y0), ImVec2(origin.x + width, cov_y1), kNoPoseColor);
  const auto& poses = s.frame_poses();
  const auto& keys = s.keyframes();
  for (int px = 0; px < static_cast<int>(width); ++px) {
    const int64_t a = frame_of(origin.x + px), b = std::max(a, frame_of(origin.x + px + 1) - 1);
    ImU32 color = 0;
    auto k = keys.lower_bound(a);
    if (k != keys.end() && k->first <= b) color = kKeyframeColor;
    else if (auto p = poses.lower_bound(a); p != poses.end() && p->first <= b) color = ProvenanceColor(p->second.source);
    if (color) dl->AddRectFilled(ImVec2(origin.x + px, cov_y0), ImVec2(origin.x + px + 1, cov_y1), color);
  }
  // Tracking gaps over the coverage lane: black for frames without content (scope out), red where the twin was
  // lost and not found again; re-acquired frames as yellow ticks.
  for (const TrackGap& g : s.gaps()) {
    if (g.last < t.view_first || g.first > t.view_last) continue;
    const float x0 = x_of(static_cast<double>(g.first)), x1 = std::max(x_of(g.last + 1.0), x0 + 1.0f);
    const ImU32 color = g.reason == "no_content" ? kGapNoContentColor : kGapLostColor;
    dl->AddRectFilled(ImVec2(x0, cov_y0), ImVec2(x1, cov_y1), color);
  }
  for (auto p = poses.lower_bound(t.view_first); p != poses.end() && p->first <= t.view_last; ++p) {
    if (!p->second.quality.reacquired) continue;
    const float x = x_of(p->first + 0.5);
    dl->AddLine(ImVec2(x, cov_y0 - 3), ImVec2(x, cov_y1), kReacquiredColor, 2.0f);
  }
  // Keyframe markers (diamonds).
  const float mk_y = cov_y1 + marker_h * 0.5f + 2;
  for (auto it = keys.lower_bound(t.view_first); it != keys.end() && it->first <= t.view_last; ++it) {
    const float x = x_of(it->first + 0.5);
    dl->AddQuadFilled(ImVec2(x, mk_y - 6), ImVec2(x + 5, mk_y), ImVec2(x, mk_y + 6), ImVec2(x - 5, mk_y), kKeyframeColor);
  }
  // Open anomaly flags: magenta bars under the markers (N walks them).
  for (const AnomalyRecord& a : OpenReviewQueue(app)) {
    if (a.last < t.view_first || a.first > t.view_last) continue;
    const float x0 = x_of(static_cast<double>(a.first)), x1 = std::max(x_of(a.last + 1.0), x0 + 2.0f);
    dl->AddRectFilled(ImVec2(x0, origin.y + height - 4), ImVec2(x1, origin.y + height), kFlagColor);
  }
  // Scrubber.
  const float cx = x_of(s.frame() + 0.5);
  dl->AddLine(ImVec2(cx, origin.y), ImVec2(cx, origin.y + height), kScrubberColor, 2.0f);
  if (app.shown_frame >= 0 && app.shown_frame != s.frame()) {
    const float sx = x_of(app.shown_frame + 0.5);
    dl->AddLine(ImVec2(sx, origin.y), ImVec2(sx, origin.y + height), IM_COL32(255, 80, 80, 90), 1.0f);
  }
  ImGuiIO& io = ImGui::GetIO();
  // Dragging the scrubber shows scrub-proxy frames (when there is a proxy); the exact frame follows the release.
  app.scrubbing = active && ImGui::IsMouseDown(ImGuiMouseButton_Left);
  if (app.scrubbing) {
    const int64_t f = std::clamp<int64_t>(frame_of(io.MousePos.x), 0, n - 1);
    if (f != s.frame()) GoToFrame(app, f);
  }
  if (hovered) {
    const int64_t f = std::clamp<int64_t>(frame_of(io.MousePos.x), 0, n - 1);
    const char* state = "";
    for (const TrackGap& g : s.gaps())
      if (f >= g.first && f <= g.last) state = g.reason == "no_content" ? "  (no content: no pose)" : "  (lost: no pose)";
    if (auto p = poses.find(f); p != poses.end() && p->second.quality.reacquired) state = "  (re-acquired)";
    ImGui::SetTooltip("frame %lld  %s%s%s", static_cast<long long>(f), FormatTime(f / s.fps()).c_str(),
                      keys.count(f) ? "  (keyframe)" : "", state);
    if (io.MouseWheel != 0) {
      const double factor = io.MouseWheel > 0 ? 0.8 : 1.25;
      const double new_span = std::clamp(span * factor, 10.0, static_cast<double>(n));
      const double anchor = t.view_first + (io.MousePos.x - origin.x) / width * span;
      const double first = anchor - (anchor - t.view_first) * new_span / span;
      t.view_first = std::clamp<int64_t>(static_cast<int64_t>(std::round(first)), 0, n - 1);
      t.view_last = std::clamp<int64_t>(t.view_first + static_cast<int64_t>(new_span) - 1, t.view_first, n - 1);
    }
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Middle)) {
      const int64_t shift = static_cast<int64_t>(-io.MouseDelta.x / width * span);
      const int64_t len = t.view_last - t.view_first;
      t.view_first = std::clamp<int64_t>(t.view_first + shift, 0, std::max<int64_t>(n - 1 - len, 0));
      t.view_last = t.view_first + len;
    }
  }
  // Keep the playhead visible while playing.
  if (t.playing && (s.frame() < t.view_first || s.frame() > t.view_last)) {
    const int64_t len = t.view_last - t.view_first;
    t.view_first = std::clamp<int64_t>(s.frame(), 0, std::max<int64_t>(n - 1 - len, 0));
    t.view_last = t.view_first + len;
  }
}

}  // namespace twinlabel::ui
