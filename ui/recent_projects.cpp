#include "ui/recent_projects.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "ui/config_paths.h"

namespace twinlabel::ui {
namespace {

std::filesystem::path RecentFile() { return ConfigFilePath("recent.txt"); }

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
