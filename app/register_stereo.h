#pragma once
// `twinlabel register stereo`: the twin registered to a stereo pair (SGBM cloud in the twin's projected region,
// then ICP from the initial pose); prints cam_from_twin with the fit figures and can write the cloud as PLY.
#include <CLI/CLI.hpp>
#include <functional>

namespace twinlabel::app {

// Adds the "stereo" subcommand to `register_command`; `run` is set to its runner (called when it was parsed).
CLI::App* SetupRegisterStereo(CLI::App& register_command, std::function<int()>* run);

}  // namespace twinlabel::app
