#pragma once
// The workstation's navigation step (session/navigation.h): goes to the target and says what is there in the
// flash line, or that there is none in that direction.
#include "session/navigation.h"
#include "ui/app_state.h"

namespace twinlabel::ui {

// Goes to the next (forward) or previous target from the current frame; returns whether it moved.
bool Navigate(AppState& app, NavTarget target, bool forward);

}  // namespace twinlabel::ui
