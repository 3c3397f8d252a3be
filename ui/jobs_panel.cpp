// Background jobs (core/job.h): progress, status text, cancel; finished jobs can be cleared.
#include <imgui.h>

#include "ui/background_jobs.h"
#include "ui/panels.h"

namespace twinlabel::ui {

namespace {

void StartButtons(AppState& app) {
  if (!app.session) return;
  const bool tracking = JobRunning(app, "track");
  ImGui::BeginDisabled(tracking || app.session->keyframes().empty());
  if (ImGui::Button("Track sequence (Ctrl+T)")) StartTrackJob(app, /*force=*/false);
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("propagate the keyframe poses to every frame (intervals whose keyframes changed)");
  ImGui::SameLine();
  if (ImGui::Button("Re-track all")) StartTrackJob(app, /*force=*/true);
  ImGui::EndDisabled();
  ImGui::BeginDisabled(JobRunning(app, "scrub proxy") || !app.session->video());
  if (ImGui::Button(app.proxy ? "Rebuild scrub proxy" : "Build scrub proxy")) StartScrubProxyJob(app);
  ImGui::EndDisabled();
  // Wrapped: the side panel may be narrower than the line.
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
  if (app.proxy)
    ImGui::TextWrapped("scrub proxy: %dx%d, shown while the timeline is dragged", app.proxy->info().width,
                       app.proxy->info().height);
  else
    ImGui::TextWrapped("no scrub proxy: dragging the timeline decodes full frames");
  ImGui::PopStyleColor();
  ImGui::Separator();
}

}  // namespace

void DrawJobsPanel(AppState& app) {
  StartButtons(app);
  DrawTrainSection(app);
  const std::vector<TaskInfo> tasks = app.tasks.List();
  if (tasks.empty()) ImGui::TextDisabled("no background jobs");
  for (const TaskInfo& t : tasks) {
    ImGui::PushID(static_cast<int>(t.id));
    ImGui::Text("%s [%s] %.1f s", t.name.c_str(), JobStateName(t.state), t.wall_s);
    ImGui::ProgressBar(static_cast<float>(t.progress), ImVec2(-70, 0));
    ImGui::SameLine();
    ImGui::BeginDisabled(t.finished() || t.cancel_requested);
    if (ImGui::Button("Cancel")) app.tasks.Cancel(t.id);
    ImGui::EndDisabled();
    if (t.state == JobState::kFailed) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", t.message.c_str());
    else if (!t.message.empty()) ImGui::TextWrapped("%s", t.message.c_str());
    ImGui::PopID();
  }
  if (!tasks.empty() && ImGui::Button("Clear finished")) app.tasks.ClearFinished();
  ImGui::Separator();
  ImGui::TextDisabled("messages");
  for (auto it = app.log.rbegin(); it != app.log.rend(); ++it) ImGui::TextWrapped("%s", it->c_str());
}

}  // namespace twinlabel::ui
