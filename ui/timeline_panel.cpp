// Timeline: transport buttons, frame/time fields, a zoomable bar (provenance coverage, keyframes, gaps, re-acquired
// frames, weak spans, observed contours, open flags, the scrubber) and under it a minimap of the whole sequence
// with the visible window. Every lane is aggregated per screen column (session/timeline_bins.h), so the drawing costs
// the same at 300 and at 300,000 frames. Wheel over the bar zooms about the cursor; left drag scrubs; right or
// middle drag pans; a click or drag on the minimap moves the window there.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "session/timeline_bins.h"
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

// What the lanes need besides the Session's maps, re-derived only when the poses or contours change.
struct TimelineCache {
  const Session* session = nullptr;
  uint64_t poses_revision = ~uint64_t{0}, contours_revision = ~uint64_t{0};
  std::vector<int64_t> reacquired, contour_frames;
  std::vector<FrameSpan> weak;
};

TimelineInputs Inputs(AppState& app, const std::vector<AnomalyRecord>& flags) {
  static TimelineCache cache;
  Session& s = *app.session;
  if (cache.session != &s || cache.poses_revision != s.poses_revision()) {
    cache.reacquired = ReacquiredFrames(s.frame_poses());
    cache.weak = s.WeakSpans();
    cache.poses_revision = s.poses_revision();
  }
  if (cache.session != &s || cache.contours_revision != s.contours_revision()) {
    cache.contour_frames.clear();
    for (const auto& [frame, list] : s.contours()) cache.contour_frames.push_back(frame);
    cache.contours_revision = s.contours_revision();
  }
  cache.session = &s;
  TimelineInputs in;
  in.keyframes = &s.keyframes();
  in.poses = &s.frame_poses();
  in.gaps = &s.gaps();
  in.flags = &flags;
  in.weak_spans = &cache.weak;
  in.reacquired = &cache.reacquired;
  in.contour_frames = &cache.contour_frames;
  return in;
}

ImU32 CoverageColor(int code) {
  if (code == kCoverageKeyframe) return kKeyframeColor;
  return ProvenanceColor(static_cast<PoseSource>(code - kCoverageSource));
}

// Draws runs of one lane as rectangles over [y0, y1) from x = left; returns how many it drew.
template <typename Codes, typename ColorOf>
int DrawLane(ImDrawList* dl, float left, float y0, float y1, const Codes& codes, ColorOf color_of,
             float min_w = 1.0f) {
  int drawn = 0;
  for (const TimelineRun& r : TimelineRuns(codes)) {
    const float x0 = left + static_cast<float>(r.x0), x1 = std::max(left + static_cast<float>(r.x1), x0 + min_w);
    dl->AddRectFilled(ImVec2(x0, y0), ImVec2(x1, y1), color_of(r.code));
    ++drawn;
  }
  return drawn;
}

// The minimap: the whole sequence's coverage, gaps and flags, with the visible window outlined. A click or drag
// centres the window on the frame under the cursor.
void Minimap(AppState& app, const TimelineInputs& in, int64_t n) {
  TimelineState& t = app.timeline;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = std::max(ImGui::GetContentRegionAvail().x, 50.0f), height = 10;
  ImGui::InvisibleButton("##minimap", ImVec2(width, height));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const TimelineBins bins = AggregateTimeline(in, 0, n - 1, static_cast<int>(width));
  dl->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height), kNoPoseColor);
  int drawn = 1;
  drawn += DrawLane(dl, origin.x, origin.y, origin.y + height - 3, bins.coverage, CoverageColor);
  drawn += DrawLane(dl, origin.x, origin.y, origin.y + height - 3, bins.gap,
                    [](int code) { return code == kGapNoContent ? kGapNoContentColor : kGapLostColor; });
  drawn += DrawLane(dl, origin.x, origin.y + height - 3, origin.y + height, bins.flag,
                    [](int) { return kFlagColor; });
  const float x0 = origin.x + bins.ColumnOf(t.view_first), x1 = origin.x + bins.ColumnOf(t.view_last) + 1.0f;
  dl->AddRectFilled(ImVec2(x0, origin.y), ImVec2(x1, origin.y + height), IM_COL32(255, 255, 255, 40));
  dl->AddRect(ImVec2(x0, origin.y), ImVec2(x1, origin.y + height), IM_COL32(255, 255, 255, 200));
  const float cx = origin.x + bins.ColumnOf(app.session->frame()) + 0.5f;
  dl->AddLine(ImVec2(cx, origin.y), ImVec2(cx, origin.y + height), kScrubberColor, 1.0f);
  drawn += 4;
  app.layout_report.timeline_draw_calls += drawn;
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("the whole sequence: click or drag to move the visible window (%lld frames) there",
                      static_cast<long long>(t.view_last - t.view_first + 1));
  if (ImGui::IsItemActive() && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
    const int64_t centre = bins.FirstFrame(std::clamp(static_cast<int>(ImGui::GetIO().MousePos.x - origin.x), 0,
                                                      bins.columns - 1));
    const int64_t half = (t.view_last - t.view_first) / 2;
    std::tie(t.view_first, t.view_last) = PanTimelineRange(t.view_first, t.view_last, n, centre - half - t.view_first);
  }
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
  app.layout_report.timeline_draw_calls = 0;

  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = std::max(ImGui::GetContentRegionAvail().x, 50.0f);
  const float ruler_h = 14, coverage_h = 12, marker_h = 14;
  const float height = ruler_h + coverage_h + marker_h + 4;
  ImGui::InvisibleButton("##timeline", ImVec2(width, height),
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                             ImGuiButtonFlags_MouseButtonMiddle);
  const bool hovered = ImGui::IsItemHovered(), active = ImGui::IsItemActive();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const double span = static_cast<double>(t.view_last - t.view_first + 1);
  auto x_of = [&](double frame) { return origin.x + static_cast<float>((frame - t.view_first) / span * width); };
  auto frame_of = [&](float x) {
    return static_cast<int64_t>(std::floor(t.view_first + (x - origin.x) / width * span));
  };
  int drawn = 0;

  dl->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height), IM_COL32(30, 30, 34, 255));
  // Ruler ticks every power-of-ten-ish step (at most one per 70 px).
  const double target_px = 70.0;
  double step = 1;
  const double kMultipliers[3] = {2.0, 2.5, 2.0};  // 1, 2, 5, 10, 20, 50 ...
  for (int i = 0; step / span * width < target_px && i < 60; ++i) step *= kMultipliers[i % 3];
  for (double fr = std::ceil(t.view_first / step) * step; fr <= t.view_last; fr += step) {
    const float x = x_of(fr);
    dl->AddLine(ImVec2(x, origin.y), ImVec2(x, origin.y + 5), IM_COL32(150, 150, 150, 255));
    dl->AddText(ImVec2(x + 2, origin.y), IM_COL32(150, 150, 150, 255), std::to_string(static_cast<int64_t>(fr)).c_str());
    drawn += 2;
  }
  // Every lane aggregated per screen column: a keyframe wins the coverage column, else the first pose's provenance.
  const std::vector<AnomalyRecord> flags = OpenReviewQueue(app);
  const TimelineInputs in = Inputs(app, flags);
  const TimelineBins bins = AggregateTimeline(in, t.view_first, t.view_last, static_cast<int>(width));
  const float cov_y0 = origin.y + ruler_h, cov_y1 = cov_y0 + coverage_h;
  dl->AddRectFilled(ImVec2(origin.x, cov_y0), ImVec2(origin.x + width, cov_y1), kNoPoseColor);
  drawn += 1 + DrawLane(dl, origin.x, cov_y0, cov_y1, bins.coverage, CoverageColor);
  // Weak spans (interpolated, low confidence) as a thin lane at the coverage's top edge.
  drawn += DrawLane(dl, origin.x, cov_y0, cov_y0 + 3, bins.weak, [](int) { return IM_COL32(120, 170, 255, 255); });
  // Tracking gaps over the coverage lane: black for frames without content (scope out), red where the twin was
  // lost and not found again; re-acquired frames as yellow ticks.
  drawn += DrawLane(dl, origin.x, cov_y0, cov_y1, bins.gap,
                    [](int code) { return code == kGapNoContent ? kGapNoContentColor : kGapLostColor; });
  drawn += DrawLane(dl, origin.x, cov_y0 - 3, cov_y1, bins.reacquired, [](int) { return kReacquiredColor; }, 2.0f);
  // Keyframe markers: a diamond per run of columns holding keyframes (one when they are denser than the pixels).
  const float mk_y = cov_y1 + marker_h * 0.5f + 2;
  for (const TimelineRun& r : TimelineRuns(bins.keyframe)) {
    const bool one = r.x1 - r.x0 <= 1 || bins.FirstFrame(r.x0) == bins.LastFrame(r.x1 - 1);
    if (one) {
      const float x = r.x1 - r.x0 > 1 ? x_of(bins.FirstFrame(r.x0) + 0.5) : origin.x + r.x0 + 0.5f;
      dl->AddQuadFilled(ImVec2(x, mk_y - 6), ImVec2(x + 5, mk_y), ImVec2(x, mk_y + 6), ImVec2(x - 5, mk_y),
                        kKeyframeColor);
    } else {  // keyframes in every column of the run: a bar
      dl->AddRectFilled(ImVec2(origin.x + r.x0, mk_y - 3), ImVec2(origin.x + r.x1, mk_y + 3), kKeyframeColor);
    }
    ++drawn;
  }
  // Frames with observed contours: green ticks under the keyframe markers.
  drawn += DrawLane(dl, origin.x, mk_y + 4, mk_y + 8, bins.contour, [](int) { return IM_COL32(80, 230, 120, 255); },
                    2.0f);
  // Open anomaly flags: magenta bars at the bottom (N walks them).
  drawn += DrawLane(dl, origin.x, origin.y + height - 4, origin.y + height, bins.flag, [](int) { return kFlagColor; },
                    2.0f);
  // Scrubber.
  const float cx = x_of(s.frame() + 0.5);
  dl->AddLine(ImVec2(cx, origin.y), ImVec2(cx, origin.y + height), kScrubberColor, 2.0f);
  ++drawn;
  if (app.shown_frame >= 0 && app.shown_frame != s.frame()) {
    const float sx = x_of(app.shown_frame + 0.5);
    dl->AddLine(ImVec2(sx, origin.y), ImVec2(sx, origin.y + height), IM_COL32(255, 80, 80, 90), 1.0f);
    ++drawn;
  }
  app.layout_report.timeline_draw_calls += drawn;
  ImGuiIO& io = ImGui::GetIO();
  // Dragging the scrubber shows scrub-proxy frames (when there is a proxy); the exact frame follows the release.
  app.scrubbing = active && ImGui::IsMouseDown(ImGuiMouseButton_Left);
  if (app.scrubbing) {
    const int64_t f = std::clamp<int64_t>(frame_of(io.MousePos.x), 0, n - 1);
    if (f != s.frame()) GoToFrame(app, f);
  }
  // Right or middle drag pans the visible range.
  if (active && (ImGui::IsMouseDragging(ImGuiMouseButton_Right) || ImGui::IsMouseDragging(ImGuiMouseButton_Middle))) {
    const int64_t shift = static_cast<int64_t>(std::lround(-io.MouseDelta.x / width * span));
    std::tie(t.view_first, t.view_last) = PanTimelineRange(t.view_first, t.view_last, n, shift);
  }
  if (hovered) {
    const int64_t f = std::clamp<int64_t>(frame_of(io.MousePos.x), 0, n - 1);
    const char* state = "";
    for (const TrackGap& g : s.gaps())
      if (f >= g.first && f <= g.last) state = g.reason == "no_content" ? "  (no content: no pose)" : "  (lost: no pose)";
    if (auto p = s.frame_poses().find(f); p != s.frame_poses().end() && p->second.quality.reacquired)
      state = "  (re-acquired)";
    ImGui::SetTooltip("frame %lld  %s%s%s%s\nwheel: zoom, right/middle drag: pan, minimap below: the whole sequence",
                      static_cast<long long>(f), FormatTime(f / s.fps()).c_str(),
                      s.keyframes().count(f) ? "  (keyframe)" : "", s.FrameContours(f).empty() ? "" : "  (contours)",
                      state);
    if (io.MouseWheel != 0) {
      const double anchor = t.view_first + (io.MousePos.x - origin.x) / width * span;
      std::tie(t.view_first, t.view_last) =
          ZoomTimelineRange(t.view_first, t.view_last, n, anchor, io.MouseWheel > 0 ? 0.8 : 1.25);
    }
  }
  // Keep the playhead visible while playing.
  if (t.playing && (s.frame() < t.view_first || s.frame() > t.view_last))
    std::tie(t.view_first, t.view_last) = PanTimelineRange(t.view_first, t.view_last, n, s.frame() - t.view_first);
  Minimap(app, in, n);
}

}  // namespace twinlabel::ui
