// Global shortcuts (ImGui 1.86 key API: GLFW key codes in io.KeysDown). Ignored while a text field has focus.
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "session/manipulation.h"
#include "ui/background_jobs.h"
#include "ui/contour_view.h"
#include "ui/navigation_actions.h"
#include "ui/panels.h"
#include "ui/twin_view_actions.h"

namespace twinlabel::ui {
namespace {

bool Pressed(int key, bool repeat = true) { return ImGui::IsKeyPressed(key, repeat); }

void Nudges(AppState& app) {
  ImGuiIO& io = ImGui::GetIO();
  Session& s = *app.session;
  if (!io.KeyAlt || !s.has_pose()) return;
  const double scale = ModifierScale(io.KeyShift, io.KeyCtrl);
  const Eigen::Vector3d pivot = s.twin_centroid();
  struct Move { int key; Eigen::Vector3d delta; };
  const Move moves[] = {{GLFW_KEY_LEFT, {-1, 0, 0}}, {GLFW_KEY_RIGHT, {1, 0, 0}}, {GLFW_KEY_UP, {0, -1, 0}},
                        {GLFW_KEY_DOWN, {0, 1, 0}},  {GLFW_KEY_PAGE_UP, {0, 0, -1}}, {GLFW_KEY_PAGE_DOWN, {0, 0, 1}}};
  for (const Move& m : moves)
    if (Pressed(m.key)) app.Report(s.SetPose(NudgeTranslation(s.pose(), scale * m.delta), "nudge translation"));
  const Move turns[] = {{GLFW_KEY_W, {1, 0, 0}}, {GLFW_KEY_S, {-1, 0, 0}}, {GLFW_KEY_A, {0, -1, 0}},
                        {GLFW_KEY_D, {0, 1, 0}}, {GLFW_KEY_Q, {0, 0, -1}}, {GLFW_KEY_E, {0, 0, 1}}};
  for (const Move& m : turns)
    if (Pressed(m.key))
      app.Report(s.SetPose(NudgeRotation(s.pose(), m.delta, scale * M_PI / 180.0, pivot), "nudge rotation"));
}

// View presets: Shift+1..6, and Blender's numpad keys (1 front, 3 side, 7 top; Ctrl for the opposite side).
void ViewKeys(AppState& app, bool ctrl, bool shift) {
  if (!ctrl && shift) {
    for (int p = 0; p < kNumViewPresets; ++p)
      if (Pressed(GLFW_KEY_1 + p, false)) ApplyViewPreset(app, static_cast<ViewPreset>(p));
    if (Pressed(GLFW_KEY_F, false)) FitTwinInView(app);
  }
  if (shift) return;
  const struct { int key; ViewPreset plain, with_ctrl; } numpad[] = {
      {GLFW_KEY_KP_1, ViewPreset::kAnterior, ViewPreset::kPosterior},
      {GLFW_KEY_KP_3, ViewPreset::kLateral, ViewPreset::kMedial},
      {GLFW_KEY_KP_7, ViewPreset::kSuperior, ViewPreset::kInferior}};
  for (const auto& n : numpad)
    if (Pressed(n.key, false)) ApplyViewPreset(app, ctrl ? n.with_ctrl : n.plain);
  if (!ctrl && Pressed(GLFW_KEY_KP_DECIMAL, false)) FitTwinInView(app);
}

}  // namespace

void HandleShortcuts(AppState& app) {
  ImGuiIO& io = ImGui::GetIO();
  const bool ctrl = io.KeyCtrl, shift = io.KeyShift, alt = io.KeyAlt;
  // Held arrows step by the clock (ui/held_key_stepper.h), not by ImGui's per-frame key repeat. They are sampled
  // before any early return, so a key held through a text field or a modifier does not end in a burst of steps.
  const bool stepping_keys = !io.WantTextInput && !ctrl && !alt && app.session != nullptr;
  const int steps_forward = app.step_forward.Update(stepping_keys && ImGui::IsKeyDown(GLFW_KEY_RIGHT), app.now_s);
  const int steps_back = app.step_back.Update(stepping_keys && ImGui::IsKeyDown(GLFW_KEY_LEFT), app.now_s);
  if (io.WantTextInput) return;
  bool question = false;
  for (int i = 0; i < io.InputQueueCharacters.Size; ++i) question |= io.InputQueueCharacters[i] == '?';
  if (question || Pressed(GLFW_KEY_F1, false)) app.show_help = !app.show_help;
  if (ctrl && Pressed(GLFW_KEY_Q, false)) app.quit_requested = true;
  if (ctrl && Pressed(GLFW_KEY_O, false)) app.show_project_browser = true;
  if (Pressed(GLFW_KEY_ESCAPE, false)) app.show_help = app.show_guide = app.show_about = app.show_legend = false;
  if (!app.session) return;
  Session& s = *app.session;
  if (ctrl && Pressed(GLFW_KEY_S, false)) {
    app.Report(s.SaveUiState("frame", std::to_string(s.frame())));
    app.Flash("saved");
  }
  if (ctrl && Pressed(GLFW_KEY_Z)) {
    if (s.editing()) app.Report(s.EndPoseEdit("align twin"));
    app.Report(shift ? s.Redo() : s.Undo());
    app.overlay_dirty = true;
    app.Flash(shift ? "redo" : "undo", 1.0);
  }
  if (ctrl && Pressed(GLFW_KEY_Y)) app.Report(s.Redo());
  if (ctrl && Pressed(GLFW_KEY_G, false)) app.show_goto = true;
  if (ctrl && !shift && Pressed(GLFW_KEY_T, false)) StartTrackJob(app, /*force=*/false);
  if (alt) {
    Nudges(app);
    return;
  }
  ViewKeys(app, ctrl, shift);
  if (ctrl) return;
  const int64_t f = s.frame();
  if (Pressed(GLFW_KEY_SPACE, false)) {
    app.timeline.playing = !app.timeline.playing;
    app.timeline.play_clock_s = 0;
  }
  const int64_t step = shift ? 10 : 1;
  if (steps_forward != steps_back) GoToFrame(app, f + step * (steps_forward - steps_back));
  if (Pressed(GLFW_KEY_HOME, false)) GoToFrame(app, 0);
  if (Pressed(GLFW_KEY_END, false)) GoToFrame(app, s.frame_count() - 1);
  if (Pressed(GLFW_KEY_PAGE_UP)) Navigate(app, NavTarget::kKeyframe, false);
  if (Pressed(GLFW_KEY_PAGE_DOWN)) Navigate(app, NavTarget::kKeyframe, true);
  if (Pressed(GLFW_KEY_S)) Navigate(app, NavTarget::kSuggestion, !shift);
  if (Pressed(GLFW_KEY_W)) Navigate(app, NavTarget::kWeakSpan, !shift);
  if (Pressed(GLFW_KEY_K, false)) {
    if (s.editing()) app.Report(s.EndPoseEdit("align twin"));
    const bool had = s.keyframes().count(s.frame()) > 0;
    Status st = s.ToggleKeyframe();
    app.Report(st);
    if (st.ok()) app.Flash(had ? "keyframe removed" : "keyframe set at frame " + std::to_string(s.frame()));
  }
  if (Pressed(GLFW_KEY_N)) Navigate(app, NavTarget::kFlag, !shift);
  // Keyframe proposals (Review > Proposals): P / Shift+P step, Enter accepts, X rejects the one shown.
  if (Pressed(GLFW_KEY_P)) StepProposal(app, !shift);
  if (!app.contour_draw.drawing && (Pressed(GLFW_KEY_ENTER, false) || Pressed(GLFW_KEY_KP_ENTER, false)))
    AcceptShownProposal(app);
  if (Pressed(GLFW_KEY_X, false)) RejectShownProposal(app);
  if (Pressed(GLFW_KEY_G)) Navigate(app, NavTarget::kGap, !shift);
  if (!shift && Pressed(GLFW_KEY_F, false)) app.view.fit_pending = true;
  if (Pressed(GLFW_KEY_L, false)) app.landmarks.active = !app.landmarks.active;
  if (!shift && Pressed(GLFW_KEY_C, false) && !app.contour_draw.drawing) StartContourDrawing(app);
  for (int i = 0; i < 9; ++i) {
    if (shift || !Pressed(GLFW_KEY_1 + i, false) || i >= static_cast<int>(app.styles.size())) continue;
    app.styles[i].visible = !app.styles[i].visible;
    if (PatientTwin* twin = s.mutable_twin()) twin->structures[i].visible = app.styles[i].visible;
  }
}

}  // namespace twinlabel::ui
