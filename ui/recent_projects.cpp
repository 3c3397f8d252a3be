#include "ui/recent_projects.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace twinlabel::ui {
namespace {

std::filesystem::path RecentFile() {
  namespace fs = std::filesystem;
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) return fs::path(xdg) / "twinlabel" / "recent.txt";
  if (const char* home = std::getenv("HOME"); home && *home)
    return fs::path(home) / ".config" / "twinlabel" / "recent.txt";
  return fs::temp_directory_path() / "twinlabel-recent.txt";
}

}  // namespace

std::vector<std::string> LoadRecentProjects() {
  std::vector<std::string> out;
  std::ifstream in(RecentFile());
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

void AddRecentProject(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string abs = fs::absolute(path).lexically_normal().string();
  std::vector<std::string> list = LoadRecentProjects();
  list.erase(std::remove(list.begin(), list.end(), abs), list.end());
  list.insert(list.begin(), abs);
  if (list.size() > 12) list.resize(12);
  std::error_code ec;
  fs::create_directories(RecentFile().parent_path(), ec);
  std::ofstream out(RecentFile());
  for (const std::string& p : list) out << p << "\n";
}

}  // namespace twinlabel::ui
