// The Jobs tab's Train form: `twinlabel train` on the open project (whole project, one held-out patient or LOPO;
// epochs; output folder) as a background task with progress and cancel (session/train_task.h), its trainer's last
// lines while it runs and Table 1 when it is done.
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "session/train_task.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

enum class Split { kNone = 0, kHoldout = 1, kLopo = 2 };

struct TrainPanelState {
  std::string project;  // the project the form was filled for (refilled when another opens)
  int split = static_cast<int>(Split::kLopo);
  char patient[128] = "";
  int epochs = 30;
  char out_dir[1024] = "";
  std::optional<TrainTask> task;
};

TrainPanelState& State() {
  static TrainPanelState state;
  return state;
}

void Fill(TrainPanelState& st, Session& s) {
  st.project = s.store().path();
  std::snprintf(st.patient, sizeof st.patient, "%s", s.sequence().patient_id.c_str());
  const std::filesystem::path out = std::filesystem::path(st.project).parent_path() / "trained_model";
  std::snprintf(st.out_dir, sizeof st.out_dir, "%s", out.string().c_str());
}

void Start(AppState& app, TrainPanelState& st) {
  TrainOptions options;
  options.projects = {st.project};
  options.out_dir = st.out_dir;
  options.epochs = st.epochs;
  options.lopo = st.split == static_cast<int>(Split::kLopo);
  if (st.split == static_cast<int>(Split::kHoldout)) options.holdout = st.patient;
  StatusOr<TrainTask> task = StartTrainTask(app.tasks, options);
  if (!app.Report(task.status())) return;
  st.task = std::move(*task);
  app.Flash("training started (Jobs tab)");
}

}  // namespace

void DrawTrainSection(AppState& app) {
  if (!app.session) return;
  TrainPanelState& st = State();
  if (st.project != app.session->store().path()) Fill(st, *app.session);
  if (!ImGui::CollapsingHeader("Train a model on this project")) return;
  const bool running = app.tasks.Running(kTrainTask);
  ImGui::BeginDisabled(running);
  ImGui::Combo("split", &st.split, "all patients (no hold-out)\0hold out one patient\0LOPO (every patient)\0");
  if (st.split == static_cast<int>(Split::kHoldout)) ImGui::InputText("patient", st.patient, sizeof st.patient);
  ImGui::SetNextItemWidth(90);
  ImGui::InputInt("epochs", &st.epochs);
  st.epochs = std::max(st.epochs, 0);
  ImGui::InputText("out", st.out_dir, sizeof st.out_dir);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("receives data/, folds/ or model/, table1.md, train_report.json");
  if (ImGui::Button("Train")) Start(app, st);
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("as `twinlabel train`: every twin needs prototype_from_twin (register canonical); the trainer "
                      "needs python3-torch, python3-onnx and python3-pil (make train-deps)");
  if (running && st.task) {
    ImGui::SameLine();
    if (ImGui::Button("Cancel training")) app.tasks.Cancel(st.task->handle.id);
  }
  if (!st.task) return;
  for (const std::string& line : st.task->progress->LastLines(4)) ImGui::TextDisabled("%s", line.c_str());
  if (std::optional<TrainResult> result = st.task->progress->result()) {
    if (!result->model.empty()) ImGui::TextWrapped("model: %s", result->model.c_str());
    for (const TrainFoldResult& f : result->folds) {
      ImGui::TextWrapped("fold %s: %s", f.patient.c_str(), f.model.c_str());
      if (f.frames_outside_training_range > 0)
        ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.2f, 1.0f), "%lld frames of %s outside the training data",
                           static_cast<long long>(f.frames_outside_training_range), f.patient.c_str());
    }
    const std::string table = TrainTable(*result);
    if (!table.empty()) ImGui::TextUnformatted(table.c_str());
  }
}

}  // namespace twinlabel::ui
