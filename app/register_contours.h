#pragma once
// `twinlabel register contours`: contour-guided alignment of the twin at one frame of a project's sequence to the
// frame's observed contours, from a given pose or the frame's keyframe / stored pose; can store the result as the
// keyframe.
#include <CLI/CLI.hpp>
#include <functional>

namespace twinlabel::app {

// Adds the "contours" subcommand to `register_command`; `run` is set to its runner (called when it was parsed).
CLI::App* SetupRegisterContours(CLI::App& register_command, std::function<int()>* run);

}  // namespace twinlabel::app
