#pragma once
// What the "go to frame" field accepts: a 0-based frame index ("1234"), seconds ("41.5s"), or a time
// "m:ss.mmm" / "h:mm:ss.mmm" as the timeline shows it. No ImGui here, so that tests drive it.
#include <cstdint>
#include <optional>
#include <string>

namespace twinlabel::ui {

struct FrameInput {
  int64_t frame = 0;     // clamped to [0, frame_count - 1]
  bool clamped = false;  // the text named a frame outside the sequence
};

// The frame a text names in a sequence of `frame_count` frames at `fps` (a time falls in the frame shown at it,
// to the millisecond the timeline prints); nothing when the text is none of the forms above.
std::optional<FrameInput> ParseFrameInput(const std::string& text, double fps, int64_t frame_count);

}  // namespace twinlabel::ui
