// Review panel: the anomaly flags of the sequence as a queue (open ones by default), each a row with its frames,
// type, severity and review state; clicking a row goes to the flag's first frame; Accept / Fixed / Exclude
// review the flag under the scrubber (one undo step each). N / Shift+N walk the queue from anywhere
// (shortcuts.cpp). "Run check" re-runs the detectors over the stored poses.
#include <imgui.h>

#include <cstdio>
#include <string>

#include "labelling/anomaly_detection.h"
#include "labelling/check_summary.h"
#include "labelling/keyframe_timing.h"
#include "labelling/review_queue.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

struct ReviewPanelState {
  bool show_all = false;
  char note[256] = "";
  std::string last_check;  // what the last Run check found, in words
  int64_t last_check_sequence = 0;
};

ReviewPanelState& State() {
  static ReviewPanelState state;  // one workstation window per process
  return state;
}

ImVec4 ReviewColor(ReviewState state) {
  switch (state) {
    case ReviewState::kOpen: return ImVec4(1.0f, 0.45f, 0.35f, 1.0f);
    case ReviewState::kAccepted: return ImVec4(0.55f, 0.85f, 0.55f, 1.0f);
    case ReviewState::kFixed: return ImVec4(0.5f, 0.7f, 1.0f, 1.0f);
    case ReviewState::kExcluded: return ImVec4(0.65f, 0.65f, 0.65f, 1.0f);
  }
  return ImVec4(1, 1, 1, 1);
}

}  // namespace

std::vector<AnomalyRecord> OpenReviewQueue(const AppState& app) {
  if (!app.session) return {};
  return ReviewQueue(app.session->anomalies());
}

void DrawReviewPanel(AppState& app) {
  if (!app.session) {
    ImGui::TextDisabled("no project");
    return;
  }
  Session& s = *app.session;
  ReviewPanelState& st = State();
  if (ImGui::Button("Run check")) {
    StatusOr<AnomalyCheckResult> result = s.RunCheck();
    if (app.Report(result.status())) {
      st.last_check = SummarizeAnomalyCheck(*result) + "; " + std::to_string(OpenReviewQueue(app).size()) +
                      " open in all";
      st.last_check_sequence = s.sequence().id;
      app.Flash(st.last_check, 5.0);
    }
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("run the anomaly detectors over the stored poses");
  ImGui::SameLine();
  ImGui::Checkbox("show reviewed", &st.show_all);
  if (!st.last_check.empty() && st.last_check_sequence == s.sequence().id) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.75f, 0.9f, 0.75f, 1.0f));
    ImGui::TextWrapped("%s", st.last_check.c_str());
    ImGui::PopStyleColor();
  }
  ReviewFilter filter;
  filter.open_only = !st.show_all;
  const std::vector<AnomalyRecord> queue = ReviewQueue(s.anomalies(), filter);
  const size_t open = OpenReviewQueue(app).size();
  ImGui::TextDisabled("%zu open of %zu flags  (N / Shift+N)", open, s.anomalies().size());
  if (ImGui::CollapsingHeader("Legend")) {
    ImGui::TextDisabled("Run check uses the stored poses; frame-content flags come from `twinlabel check` (it decodes");
    ImGui::TextDisabled("the video) and are kept here. Open flags keep their frames out of exports.");
    for (const AnomalyType type : AllAnomalyTypes()) {
      const std::string name = AnomalyTypeName(type);
      ImGui::BulletText("%s", AnomalyTypeLabel(name).c_str());
      ImGui::Indent();
      ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
      ImGui::TextWrapped("%s", AnomalyTypeDescription(name));
      ImGui::PopStyleColor();
      ImGui::Unindent();
    }
  }

  // Expert time per keyframe from the audit log (read only while the section is open).
  if (ImGui::CollapsingHeader("Time per keyframe")) {
    StatusOr<std::vector<AuditEntry>> audit = s.store().ReadAudit();
    if (app.Report(audit.status())) {
      const KeyframeTiming timing = ComputeKeyframeTiming(*audit);
      if (timing.empty()) ImGui::TextDisabled("no timed keyframe yet (opened and set in the workstation)");
      for (const auto* group : {&timing.manual, &timing.proposed})
        for (const auto& [author, t] : *group)
          ImGui::Text("%s, %s: %.1f s median, %.1f s p90 (%d keyframes)", author.c_str(),
                      group == &timing.manual ? "manual" : "proposed", t.median_s, t.p90_s, t.count);
    }
  }

  // The flags under the scrubber, with the review buttons.
  const std::vector<AnomalyRecord> here = FlagsAt(queue, s.frame());
  ImGui::Separator();
  if (here.empty()) {
    ImGui::TextDisabled("no flag at frame %lld", static_cast<long long>(s.frame()));
  } else {
    ImGui::InputTextWithHint("##note", "note (optional)", st.note, sizeof st.note);
    for (const AnomalyRecord& a : here) {
      ImGui::PushID(static_cast<int>(a.id));
      const std::string label = AnomalyTypeLabel(a.type);
      // Wrapped, so that a long flag line stays readable in a narrow panel.
      ImGui::PushStyleColor(ImGuiCol_Text, ReviewColor(a.review));
      if (a.first == a.last) {
        ImGui::TextWrapped("%s at %lld: %.2f (x%.1f the limit)", label.c_str(), static_cast<long long>(a.first),
                           a.value, a.severity);
      } else {
        ImGui::TextWrapped("%s %lld-%lld: %.2f (x%.1f the limit)", label.c_str(), static_cast<long long>(a.first),
                           static_cast<long long>(a.last), a.value, a.severity);
      }
      ImGui::PopStyleColor();
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s: %s", a.type.c_str(), AnomalyTypeDescription(a.type));
      struct Choice { const char* label; ReviewState state; };
      const Choice choices[] = {{"Accept", ReviewState::kAccepted}, {"Fixed", ReviewState::kFixed},
                                {"Exclude", ReviewState::kExcluded}, {"Reopen", ReviewState::kOpen}};
      bool first_button = true;
      for (const Choice& c : choices) {
        if (c.state == a.review) continue;
        if (!first_button) ImGui::SameLine();
        first_button = false;
        if (ImGui::SmallButton(c.label)) {
          Status status = s.ReviewFlag(a.id, c.state, st.note);
          app.Report(status);
          if (status.ok()) {
            app.Flash(label + " " + ReviewStateName(c.state) + " (Ctrl+Z undoes)");
            st.note[0] = '\0';
          }
        }
      }
      ImGui::PopID();
    }
  }
  ImGui::Separator();

  // The queue.
  // Columns fitted to their contents every frame (never cut; a resizable fixed column would keep the width it got
  // while the table was empty), scrolling sideways when the panel is narrow.
  const ImGuiTableFlags table_flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY | ImGuiTableFlags_ScrollX |
                                      ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_SizingFixedFit;
  if (ImGui::BeginTable("##flags", 4, table_flags, ImVec2(0, 0))) {
    ImGui::TableSetupScrollFreeze(1, 1);
    ImGui::TableSetupColumn("frames");
    ImGui::TableSetupColumn("type");
    ImGui::TableSetupColumn("sev");
    ImGui::TableSetupColumn("state");
    // Headers with tooltips saying what each column holds.
    static const char* kHeaderTips[4] = {"the flag's frames (click a row to go to its first frame)",
                                         "what was detected (hover a type for its description)",
                                         "severity: the measured value over its limit (x1 = at the limit)",
                                         "review state: open, accepted, fixed or excluded"};
    ImGui::TableNextRow(ImGuiTableRowFlags_Headers);
    for (int c = 0; c < 4; ++c) {
      ImGui::TableSetColumnIndex(c);
      ImGui::TableHeader(ImGui::TableGetColumnName(c));
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", kHeaderTips[c]);
    }
    ImGuiListClipper clipper;
    clipper.Begin(static_cast<int>(queue.size()));
    while (clipper.Step()) {
      for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
        const AnomalyRecord& a = queue[static_cast<size_t>(row)];
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        char label[64];
        if (a.first == a.last) std::snprintf(label, sizeof label, "%lld##%lld", static_cast<long long>(a.first),
                                             static_cast<long long>(a.id));
        else std::snprintf(label, sizeof label, "%lld-%lld##%lld", static_cast<long long>(a.first),
                           static_cast<long long>(a.last), static_cast<long long>(a.id));
        const bool current = a.first <= s.frame() && s.frame() <= a.last;
        if (ImGui::Selectable(label, current, ImGuiSelectableFlags_SpanAllColumns)) GoToFrame(app, a.first);
        if (ImGui::IsItemHovered() && !a.note.empty()) ImGui::SetTooltip("%s", a.note.c_str());
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(AnomalyTypeLabel(a.type).c_str());
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s: %s", a.type.c_str(), AnomalyTypeDescription(a.type));
        ImGui::TableNextColumn();
        ImGui::Text("%.1f", a.severity);
        ImGui::TableNextColumn();
        ImGui::TextColored(ReviewColor(a.review), "%s", ReviewStateName(a.review));
      }
    }
    ImGui::EndTable();
  }
}

}  // namespace twinlabel::ui
