#pragma once
// `twinlabel register learned`: per-frame poses of a sequence from an image -> pose network (ONNX + model card).
#include <CLI/CLI.hpp>
#include <functional>

namespace twinlabel::app {

// Adds the "learned" subcommand to `register_command`; `run` is set to its runner (called when it was parsed).
CLI::App* SetupRegisterLearned(CLI::App& register_command, std::function<int()>* run);

}  // namespace twinlabel::app
