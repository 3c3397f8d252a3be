// Background jobs (core/job.h): progress, status text, cancel; finished jobs can be cleared.
#include <imgui.h>

#include "ui/panels.h"

namespace twinlabel::ui {

void DrawJobsPanel(AppState& app) {
  if (app.jobs.empty()) ImGui::TextDisabled("no background jobs");
  for (size_t i = 0; i < app.jobs.size(); ++i) {
    Job& job = *app.jobs[i].job;
    ImGui::PushID(static_cast<int>(i));
    ImGui::Text("%s [%s] %.1f s", job.name().c_str(), JobStateName(job.state()), job.WallSeconds());
    ImGui::ProgressBar(static_cast<float>(job.progress()), ImVec2(-70, 0), job.status_text().c_str());
    ImGui::SameLine();
    ImGui::BeginDisabled(job.IsFinished() || job.IsCancelRequested());
    if (ImGui::Button("Cancel")) job.RequestCancel();
    ImGui::EndDisabled();
    if (job.state() == JobState::kFailed) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", job.error().c_str());
    ImGui::PopID();
  }
  if (!app.jobs.empty() && ImGui::Button("Clear finished")) {
    for (auto it = app.jobs.begin(); it != app.jobs.end();) {
      if (it->job->IsFinished()) {
        if (it->thread && it->thread->joinable()) it->thread->join();
        it = app.jobs.erase(it);
      } else {
        ++it;
      }
    }
  }
  ImGui::Separator();
  ImGui::TextDisabled("messages");
  for (auto it = app.log.rbegin(); it != app.log.rend(); ++it) ImGui::TextWrapped("%s", it->c_str());
}

}  // namespace twinlabel::ui
