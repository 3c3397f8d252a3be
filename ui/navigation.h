#pragma once
// Walking the sequence by what needs attention: keyframes, keyframe suggestions, weak (interpolated or
// low-confidence) spans, tracking gaps and open anomaly flags. Shared by the shortcuts, the Go menu and the
// timeline, so that each says the same thing in the flash line.
#include "ui/app_state.h"

namespace twinlabel::ui {

enum class NavTarget { kKeyframe, kSuggestion, kWeakSpan, kGap, kFlag };

// Goes to the next (forward) or previous target from the current frame and says what is there in the flash line,
// or that there is none in that direction. Returns whether it moved.
bool Navigate(AppState& app, NavTarget target, bool forward);

}  // namespace twinlabel::ui
