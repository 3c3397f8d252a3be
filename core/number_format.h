#pragma once
// Text for numbers in files we write: the shortest decimal that reads back as the same double, so exports are
// exact, compact and byte-identical across runs.
#include <cstdio>
#include <cstdlib>
#include <string>

namespace twinlabel {

inline std::string ShortestDouble(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace twinlabel
