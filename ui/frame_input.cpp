#include "ui/frame_input.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace twinlabel::ui {
namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

// A non-negative decimal number taking the whole text.
std::optional<double> Number(const std::string& s) {
  if (s.empty() || s[0] == '-' || s[0] == '+') return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::optional<FrameInput> ParseFrameInput(const std::string& raw, double fps, int64_t frame_count) {
  const std::string text = Trim(raw);
  if (text.empty() || frame_count <= 0) return std::nullopt;
  double frame = 0;
  if (text.find(':') != std::string::npos || text.back() == 's') {
    if (!(fps > 0)) return std::nullopt;
    double seconds = 0;
    if (text.back() == 's') {
      const std::optional<double> v = Number(text.substr(0, text.size() - 1));
      if (!v) return std::nullopt;
      seconds = *v;
    } else {
      std::vector<std::string> parts;
      size_t start = 0;
      for (size_t colon; (colon = text.find(':', start)) != std::string::npos; start = colon + 1)
        parts.push_back(text.substr(start, colon - start));
      parts.push_back(text.substr(start));
      if (parts.size() > 3) return std::nullopt;
      for (size_t i = 0; i < parts.size(); ++i) {
        const std::optional<double> v = Number(parts[i]);
        // Minutes and hours are whole; the seconds part may have decimals.
        if (!v || (i + 1 < parts.size() && *v != std::floor(*v))) return std::nullopt;
        seconds = seconds * 60 + *v;
      }
    }
    // The timeline prints times rounded to the millisecond: half a millisecond more takes such a time back to
    // the frame it was printed for (for any rate under 1000 fps).
    frame = std::floor((seconds + 0.0005) * fps + 1e-9);
  } else {
    const std::optional<double> v = Number(text);
    if (!v || *v != std::floor(*v)) return std::nullopt;
    frame = *v;
  }
  FrameInput out;
  const double last = static_cast<double>(frame_count - 1);
  out.clamped = frame > last;
  out.frame = static_cast<int64_t>(std::min(frame, last));
  return out;
}

}  // namespace twinlabel::ui
