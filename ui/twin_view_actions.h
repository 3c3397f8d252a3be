#pragma once
// The workstation's "bring the twin into view" actions (View > Twin view, Shift+F, Shift+1..6, numpad): Fit twin
// and the anatomical view presets, each one undoable pose edit of the current frame (session/twin_view.h does the math).
#include "session/twin_view.h"
#include "ui/app_state.h"

namespace twinlabel::ui {

// Keeps the rotation; centres the twin (all visible structures) on the image centre at half the image.
void FitTwinInView(AppState& app);

// Turns the twin to show the named face, then fits it as FitTwinInView.
void ApplyViewPreset(AppState& app, ViewPreset preset);

// The twin's view frame, recomputed only when the twin or its prototype registration changes; null without a
// session or twin, or when it cannot be computed (message in *error).
const TwinViewFrame* CurrentViewFrame(AppState& app, std::string* error = nullptr);

// Keys shown in the menu and the help overlay for a preset ("Shift+1 / Num1", ...).
const char* ViewPresetKeys(ViewPreset preset);

// The "Twin view" submenu items (inside the View menu).
void DrawTwinViewMenu(AppState& app);

}  // namespace twinlabel::ui
