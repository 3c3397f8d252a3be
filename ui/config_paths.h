#pragma once
// Where the workstation keeps its per-user files: $XDG_CONFIG_HOME/twinlabel/<name>, else ~/.config/twinlabel/<name>,
// else the temporary folder (twinlabel-<name>).
#include <filesystem>
#include <string>

namespace twinlabel::ui {

std::filesystem::path ConfigFilePath(const std::string& name);

}  // namespace twinlabel::ui
