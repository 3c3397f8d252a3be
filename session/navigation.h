#pragma once
// Walking the sequence by what needs attention: keyframes, keyframe suggestions, weak (interpolated or
// low-confidence) spans, tracking gaps and open anomaly flags. Shared by the shortcuts, the Go menu and the
// timeline (through ui/navigation_actions.h), so that each says the same thing in the flash line.
#include <cstdint>
#include <optional>
#include <string>

#include "core/status.h"
#include "session/session.h"

namespace twinlabel {

enum class NavTarget { kKeyframe, kSuggestion, kWeakSpan, kGap, kFlag };

// Where a step goes: the frame of the next target and what is there, or no frame and why there is none.
struct NavigationStep {
  std::optional<int64_t> frame;
  std::string message;  // "interpolated frames 3-5", "no tracking gap after this frame", ...
};

// The next (forward) or previous target from the session's current frame. Fails only when the target list cannot
// be read (keyframe suggestions read the stored poses).
StatusOr<NavigationStep> FindNavigationStep(const Session& session, NavTarget target, bool forward);

}  // namespace twinlabel
