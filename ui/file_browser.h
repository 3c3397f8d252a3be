#pragma once
// A small ImGui file browser of our own (no docking, no native dialogs): a folder listing with a filter by
// suffix, parent/home buttons and an editable path. Draw() returns true when the user picked a path.
#include <string>
#include <vector>

namespace twinlabel::ui {

class FileBrowser {
 public:
  // suffixes: e.g. {".twinlabel"}; empty = every file. pick_folders: folders can be chosen too.
  FileBrowser(std::vector<std::string> suffixes = {}, bool pick_folders = false);
  void SetFolder(const std::string& folder);
  const std::string& folder() const { return folder_; }
  // Draws the listing into the current window (height in pixels); true when a path was chosen (selected()).
  bool Draw(const char* id, float height);
  const std::string& selected() const { return selected_; }

 private:
  void Refresh();
  std::vector<std::string> suffixes_;
  bool pick_folders_;
  std::string folder_;
  char path_buf_[1024] = {};
  std::vector<std::pair<std::string, bool>> entries_;  // name, is folder
  std::string selected_;
  std::string error_;
};

}  // namespace twinlabel::ui
