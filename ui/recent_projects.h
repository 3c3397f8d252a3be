#pragma once
// The list of recently opened projects ($XDG_CONFIG_HOME/twinlabel/recent.txt, else ~/.config/...), newest first.
#include <string>
#include <vector>

namespace twinlabel::ui {

std::vector<std::string> LoadRecentProjects();
// Moves (or adds) an absolute path to the front; keeps at most 12 entries. Failures to write are ignored.
void AddRecentProject(const std::string& path);

}  // namespace twinlabel::ui
