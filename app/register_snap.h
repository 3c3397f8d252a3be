#pragma once
// `twinlabel register snap`: contour snap of the twin at one frame of a project's sequence (mono, or both views of
// a stereo sequence), from a given pose or the frame's keyframe / stored pose; can store the result as the keyframe.
#include <CLI/CLI.hpp>
#include <functional>

namespace twinlabel::app {

// Adds the "snap" subcommand to `register_command`; `run` is set to its runner (called when it was parsed).
CLI::App* SetupRegisterSnap(CLI::App& register_command, std::function<int()>* run);

}  // namespace twinlabel::app
