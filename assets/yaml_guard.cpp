#include "assets/yaml_guard.h"

#include <string_view>

namespace twinlabel {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// The line without trailing blanks; empty when it holds only blanks or a comment.
std::string_view Content(std::string_view line) {
  size_t first = 0;
  while (first < line.size() && IsBlank(line[first])) ++first;
  if (first == line.size() || line[first] == '#') return {};
  size_t end = line.size();
  while (end > first && IsBlank(line[end - 1])) --end;
  return line.substr(0, end);
}

bool IsMarker(std::string_view line) { return line.substr(0, 3) == "---" || line.substr(0, 3) == "..."; }

// "---" alone, or followed by a blank and a comment.
bool IsPlainDocumentStart(std::string_view line) {
  if (line.substr(0, 3) != "---") return false;
  size_t i = 3;
  while (i < line.size() && IsBlank(line[i])) ++i;
  return i == line.size() || (i > 3 && line[i] == '#');
}

}  // namespace

Status CheckYamlLayoutForOpenCv(const std::string& text) {
  std::string_view rest(text);
  if (rest.substr(0, 3) == "\xEF\xBB\xBF") rest.remove_prefix(3);
  bool seen_start = false, seen_key = false;
  for (int line_number = 1; !rest.empty(); ++line_number) {
    const size_t newline = rest.find('\n');
    const std::string_view raw = rest.substr(0, newline);
    rest.remove_prefix(newline == std::string_view::npos ? rest.size() : newline + 1);
    const std::string_view line = Content(raw);
    if (line.empty()) continue;
    const std::string where = " (line " + std::to_string(line_number) + ")";
    if (!seen_key && !seen_start && line[0] == '%') continue;  // a directive such as %YAML:1.0
    if (IsMarker(line)) {
      if (!seen_key && !seen_start && IsPlainDocumentStart(line)) {
        seen_start = true;
        continue;
      }
      return Status::Error("more than one YAML document or a misplaced '---'/'...' marker" + where +
                           "; a calibration file is one YAML document");
    }
    if (!seen_key) {
      if (IsBlank(line[0]))
        return Status::Error("the first key is indented" + where +
                             "; top-level keys of a calibration file start in the first column");
      seen_key = true;
    }
  }
  return Status::Ok();
}

}  // namespace twinlabel
