// Pose plots under the timeline: tx, ty, tz (mm), rotation angle to the first posed frame (deg) and quality
// (confidence) against frame, over the timeline's visible range, drawn with ImDrawList.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ui/panels.h"
#include "ui/provenance_colors.h"

namespace twinlabel::ui {
namespace {

struct Series {
  const char* name;
  ImU32 color;
  std::vector<std::pair<int64_t, double>> points;
};

void PlotSeries(AppState& app, const char* name, ImU32 color, const std::vector<std::pair<int64_t, double>>& points,
                float height);
void PlotSeries(AppState& app, const Series& s, float height) { PlotSeries(app, s.name, s.color, s.points, height); }

void PlotSeries(AppState& app, const char* name, ImU32 color, const std::vector<std::pair<int64_t, double>>& points,
                float height) {
  const Series s{name, color, {}};
  const TimelineState& t = app.timeline;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = std::max(ImGui::GetContentRegionAvail().x, 50.0f);
  ImGui::Dummy(ImVec2(width, height));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height), IM_COL32(26, 26, 30, 255));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& [f, v] : points)
    if (f >= t.view_first && f <= t.view_last && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  const double span = static_cast<double>(std::max<int64_t>(t.view_last - t.view_first + 1, 1));
  auto x_of = [&](double f) { return origin.x + static_cast<float>((f + 0.5 - t.view_first) / span * width); };
  if (std::isfinite(lo)) {
    if (hi - lo < 1e-6) lo -= 0.5, hi += 0.5;
    auto y_of = [&](double v) { return origin.y + height - 2 - static_cast<float>((v - lo) / (hi - lo) * (height - 4)); };
    ImVec2 prev;
    int64_t prev_f = -2;
    for (const auto& [f, v] : points) {
      if (f < t.view_first || f > t.view_last || !std::isfinite(v)) continue;
      const ImVec2 p(x_of(static_cast<double>(f)), y_of(v));
      if (prev_f == f - 1) dl->AddLine(prev, p, s.color, 1.5f);
      else dl->AddCircleFilled(p, 1.5f, s.color);
      prev = p;
      prev_f = f;
    }
    char label[96];
    std::snprintf(label, sizeof(label), "%s  [%.2f, %.2f]", s.name, lo, hi);
    dl->AddText(ImVec2(origin.x + 4, origin.y + 1), s.color, label);
  } else {
    dl->AddText(ImVec2(origin.x + 4, origin.y + 1), IM_COL32(120, 120, 120, 255), s.name);
  }
  for (const auto& [f, k] : app.session->keyframes())
    if (f >= t.view_first && f <= t.view_last)
      dl->AddLine(ImVec2(x_of(f), origin.y), ImVec2(x_of(f), origin.y + height), IM_COL32(255, 200, 40, 70));
  const float cx = x_of(static_cast<double>(app.session->frame()));
  dl->AddLine(ImVec2(cx, origin.y), ImVec2(cx, origin.y + height), IM_COL32(255, 80, 80, 200));
}

}  // namespace

void DrawPosePlotsPanel(AppState& app) {
  if (!app.session) return;
  Session& s = *app.session;
  Series tx{"tx (mm)", IM_COL32(240, 100, 100, 255), {}}, ty{"ty (mm)", IM_COL32(100, 220, 100, 255), {}},
      tz{"tz (mm)", IM_COL32(100, 150, 255, 255), {}}, rot{"rotation to first pose (deg)", IM_COL32(230, 200, 90, 255), {}},
      quality{"confidence", IM_COL32(200, 130, 230, 255), {}};
  std::optional<Rigid3> first;
  // Keyframes win over stored frame poses at the same frame.
  std::map<int64_t, std::pair<Rigid3, double>> merged;
  for (const auto& [f, p] : s.frame_poses()) merged[f] = {p.cam_from_twin, p.quality.confidence};
  for (const auto& [f, k] : s.keyframes()) merged[f] = {k.cam_from_twin, 1.0};
  for (const auto& [f, pq] : merged) {
    const Rigid3& p = pq.first;
    if (!first) first = p;
    tx.points.push_back({f, p.translation.x()});
    ty.points.push_back({f, p.translation.y()});
    tz.points.push_back({f, p.translation.z()});
    rot.points.push_back({f, RotationDistance(*first, p) * 180.0 / M_PI});
    quality.points.push_back({f, pq.second});
  }
  // Every series in the pane's height (at least 20 px each, at most 38).
  int rows = 5;
  for (const ExtraPlotSeries& extra : app.extra_plots) rows += extra.sequence_id == s.sequence().id;
  const float fit = (ImGui::GetContentRegionAvail().y - ImGui::GetStyle().ItemSpacing.y * rows) / rows;
  const float h = std::clamp(std::floor(fit), 20.0f, 38.0f);
  for (const Series* series : {&tx, &ty, &tz, &rot, &quality}) PlotSeries(app, *series, h);
  // Series other tools added for this sequence (e.g. the Learned tab's errors against the labels).
  for (const ExtraPlotSeries& extra : app.extra_plots)
    if (extra.sequence_id == s.sequence().id) PlotSeries(app, extra.name.c_str(), extra.color, extra.points, h);
}

}  // namespace twinlabel::ui
