#include "ui/twin_view_actions.h"

#include <imgui.h>

#include <optional>

namespace twinlabel::ui {
namespace {

struct FrameCache {
  const PatientTwin* twin = nullptr;
  std::optional<Rigid3> prototype_from_twin;
  std::vector<bool> visible;
  size_t vertices = 0;
  StatusOr<TwinViewFrame> frame = Status::Error("not computed");
};

bool SameRegistration(const std::optional<Rigid3>& a, const std::optional<Rigid3>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || a->IsApprox(*b, 1e-12, 1e-12);
}

// Ends a drag in progress so that the preset is its own undo step.
bool Ready(AppState& app) {
  if (!app.session || !app.session->twin() || !app.session->has_pose()) {
    app.Flash("no twin to bring into view");
    return false;
  }
  if (app.session->editing()) app.Report(app.session->EndPoseEdit("align twin"));
  return true;
}

void SetFitted(AppState& app, const Eigen::Quaterniond& rotation, const std::string& label) {
  Session& s = *app.session;
  auto fit = FitTwin(*s.twin(), rotation, s.camera().WithoutDistortion());
  if (!app.Report(fit.status())) return;
  if (app.Report(s.SetPose(fit->cam_from_twin, label))) app.Flash(label + " (Ctrl+Z undoes)", 1.5);
}

}  // namespace

const TwinViewFrame* CurrentViewFrame(AppState& app, std::string* error) {
  static FrameCache cache;
  if (!app.session || !app.session->twin()) return nullptr;
  const PatientTwin& twin = *app.session->twin();
  std::vector<bool> visible;
  for (const auto& st : twin.structures) visible.push_back(st.visible);
  if (cache.twin != &twin || !SameRegistration(cache.prototype_from_twin, twin.prototype_from_twin) ||
      cache.visible != visible || cache.vertices != twin.NumVertices()) {
    cache.twin = &twin;
    cache.vertices = twin.NumVertices();
    cache.prototype_from_twin = twin.prototype_from_twin;
    cache.visible = visible;
    cache.frame = ComputeTwinViewFrame(twin);
  }
  if (!cache.frame.ok()) {
    if (error) *error = cache.frame.status().message();
    return nullptr;
  }
  return &*cache.frame;
}

void FitTwinInView(AppState& app) {
  if (!Ready(app)) return;
  SetFitted(app, app.session->pose().rotation, "fit twin");
}

void ApplyViewPreset(AppState& app, ViewPreset preset) {
  if (!Ready(app)) return;
  std::string error;
  const TwinViewFrame* frame = CurrentViewFrame(app, &error);
  if (!frame) {
    app.Report(Status::Error(error));
    return;
  }
  SetFitted(app, PresetRotation(*frame, preset), std::string("view ") + ViewPresetName(preset));
}

const char* ViewPresetKeys(ViewPreset preset) {
  switch (preset) {
    case ViewPreset::kAnterior: return "Shift+1 / Num1";
    case ViewPreset::kPosterior: return "Shift+2 / Ctrl+Num1";
    case ViewPreset::kLateral: return "Shift+3 / Num3";
    case ViewPreset::kMedial: return "Shift+4 / Ctrl+Num3";
    case ViewPreset::kSuperior: return "Shift+5 / Num7";
    case ViewPreset::kInferior: return "Shift+6 / Ctrl+Num7";
  }
  return "";
}

void DrawTwinViewMenu(AppState& app) {
  const bool has = app.session && app.session->twin() && app.session->has_pose();
  if (ImGui::MenuItem("Fit twin", "Shift+F", false, has)) FitTwinInView(app);
  ImGui::Separator();
  std::string error;
  const TwinViewFrame* frame = has ? CurrentViewFrame(app, &error) : nullptr;
  for (int p = 0; p < kNumViewPresets; ++p) {
    const ViewPreset preset = static_cast<ViewPreset>(p);
    std::string label = ViewPresetName(preset);
    label[0] = static_cast<char>(label[0] - 'a' + 'A');
    if (frame && !frame->anatomical) label += " (guess)";
    if (ImGui::MenuItem(label.c_str(), ViewPresetKeys(preset), false, frame != nullptr)) ApplyViewPreset(app, preset);
  }
  ImGui::Separator();
  ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + 340.0f);
  if (!has) ImGui::TextDisabled("no twin or camera");
  else if (!frame) ImGui::TextDisabled("no view frame: %s", error.c_str());
  else if (frame->anatomical) ImGui::TextDisabled("%s", frame->source.c_str());
  else ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.3f, 1.0f), "%s", frame->source.c_str());
  ImGui::PopTextWrapPos();
}

}  // namespace twinlabel::ui
