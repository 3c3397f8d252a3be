#include "ui/file_browser.h"

#include <imgui.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace twinlabel::ui {
namespace fs = std::filesystem;

FileBrowser::FileBrowser(std::vector<std::string> suffixes, bool pick_folders)
    : suffixes_(std::move(suffixes)), pick_folders_(pick_folders) {
  std::error_code ec;
  SetFolder(fs::current_path(ec).string());
}

void FileBrowser::SetFolder(const std::string& folder) {
  folder_ = fs::absolute(folder).lexically_normal().string();
  std::strncpy(path_buf_, folder_.c_str(), sizeof(path_buf_) - 1);
  Refresh();
}

void FileBrowser::Refresh() {
  entries_.clear();
  error_.clear();
  std::error_code ec;
  for (fs::directory_iterator it(folder_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    const bool dir = it->is_directory(ec);
    bool show = dir || suffixes_.empty();
    for (const std::string& s : suffixes_)
      show |= name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
    if (show) entries_.push_back({name, dir});
  }
  if (ec) error_ = ec.message();
  std::sort(entries_.begin(), entries_.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
}

bool FileBrowser::Draw(const char* id, float height) {
  bool picked = false;
  ImGui::PushID(id);
  if (ImGui::Button("Up")) SetFolder(fs::path(folder_).parent_path().string());
  ImGui::SameLine();
  if (ImGui::Button("Home"))
    if (const char* home = std::getenv("HOME")) SetFolder(home);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1);
  if (ImGui::InputText("##path", path_buf_, sizeof(path_buf_), ImGuiInputTextFlags_EnterReturnsTrue)) {
    std::error_code ec;
    if (fs::is_directory(path_buf_, ec)) {
      SetFolder(path_buf_);
    } else {
      selected_ = path_buf_;
      picked = true;
    }
  }
  ImGui::BeginChild("##list", ImVec2(0, height), true);
  if (!error_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", error_.c_str());
  std::string enter;
  for (const auto& [name, dir] : entries_) {
    const std::string label = dir ? "[" + name + "]" : name;
    if (ImGui::Selectable(label.c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) {
      const std::string full = (fs::path(folder_) / name).string();
      if (dir && !(pick_folders_ && !ImGui::IsMouseDoubleClicked(0))) {
        enter = full;
      } else if (dir) {
        selected_ = full;
        picked = true;
      } else {
        selected_ = full;
        std::strncpy(path_buf_, full.c_str(), sizeof(path_buf_) - 1);
        if (ImGui::IsMouseDoubleClicked(0)) picked = true;
      }
    }
  }
  ImGui::EndChild();
  if (pick_folders_) {
    if (ImGui::Button("Choose this folder")) {
      selected_ = folder_;
      picked = true;
    }
    ImGui::SameLine();
  }
  if (!selected_.empty() && ImGui::Button("Choose")) picked = true;
  ImGui::PopID();
  if (!enter.empty()) SetFolder(enter);
  return picked;
}

}  // namespace twinlabel::ui
