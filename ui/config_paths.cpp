#include "ui/config_paths.h"

#include <cstdlib>

namespace twinlabel::ui {

std::filesystem::path ConfigFilePath(const std::string& name) {
  namespace fs = std::filesystem;
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) return fs::path(xdg) / "twinlabel" / name;
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".config" / "twinlabel" / name;
  return fs::temp_directory_path() / ("twinlabel-" + name);
}

}  // namespace twinlabel::ui
