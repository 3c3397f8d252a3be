#include "ui/layout_settings.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ui/config_paths.h"

namespace twinlabel::ui {
namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool ParseFloat(const std::string& v, float lo, float hi, float& out) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end != '\0' || !std::isfinite(d) || d < lo || d > hi) return false;
  out = static_cast<float>(d);
  return true;
}

bool ParseIndex(const std::string& v, int count, int& out) {
  if (v.size() != 1 || v[0] < '0' || v[0] >= '0' + count) return false;
  out = v[0] - '0';
  return true;
}

}  // namespace

std::string FormatLayoutSettings(const LayoutState& l) {
  std::ostringstream out;
  out << "left_width = " << l.left_width << "\n"
      << "bottom_height = " << l.bottom_height << "\n"
      << "group = " << static_cast<int>(l.group) << "\n"
      << "align_tab = " << static_cast<int>(l.align_tab) << "\n"
      << "project_tab = " << static_cast<int>(l.project_tab) << "\n"
      << "review_tab = " << static_cast<int>(l.review_tab) << "\n"
      << "bottom_tab = " << static_cast<int>(l.bottom_tab) << "\n"
      << "film_strip = " << (l.show_film_strip ? 1 : 0) << "\n"
      << "plots = " << (l.show_plots ? 1 : 0) << "\n";
  return out.str();
}

void ParseLayoutSettings(const std::string& text, LayoutState& l) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = Trim(line.substr(0, eq)), value = Trim(line.substr(eq + 1));
    int index = 0;
    float size = 0;
    if (key == "left_width" && ParseFloat(value, 100.0f, 10000.0f, size)) l.left_width = size;
    else if (key == "bottom_height" && ParseFloat(value, 40.0f, 10000.0f, size)) l.bottom_height = size;
    else if (key == "group" && ParseIndex(value, kNumPanelGroups, index)) l.group = static_cast<PanelGroup>(index);
    else if (key == "align_tab" && ParseIndex(value, kNumAlignTabs, index)) l.align_tab = static_cast<AlignTab>(index);
    else if (key == "project_tab" && ParseIndex(value, kNumProjectTabs, index))
      l.project_tab = static_cast<ProjectTab>(index);
    else if (key == "review_tab" && ParseIndex(value, kNumReviewTabs, index))
      l.review_tab = static_cast<ReviewTab>(index);
    else if (key == "bottom_tab" && ParseIndex(value, 2, index)) l.bottom_tab = static_cast<BottomTab>(index);
    else if (key == "film_strip" && ParseIndex(value, 2, index)) l.show_film_strip = index == 1;
    else if (key == "plots" && ParseIndex(value, 2, index)) l.show_plots = index == 1;
  }
  l.Select();
}

void LoadLayoutSettings(LayoutState& layout) {
  std::ifstream in(ConfigFilePath("layout.ini"));
  if (!in) return;
  std::ostringstream text;
  text << in.rdbuf();
  ParseLayoutSettings(text.str(), layout);
}

Status SaveLayoutSettings(const LayoutState& layout) {
  const std::filesystem::path path = ConfigFilePath("layout.ini");
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  std::ofstream out(path);
  out << FormatLayoutSettings(layout);
  out.close();
  if (!out) return Status::Error("cannot write the layout settings " + path.string());
  return Status::Ok();
}

}  // namespace twinlabel::ui
