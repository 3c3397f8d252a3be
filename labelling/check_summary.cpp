#include "labelling/check_summary.h"

#include <map>

namespace twinlabel {
namespace {

std::string Plural(int64_t n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

std::string SummarizeAnomalyCheck(const AnomalyCheckResult& r) {
  std::string out = "checked " + Plural(r.frames_checked, "frame", "frames") + ": ";
  const int64_t open = static_cast<int64_t>(r.open.size()), reopened = static_cast<int64_t>(r.reopened.size());
  if (open == 0 && reopened == 0) {
    out += "no flags";
  } else {
    if (open > 0) {
      std::map<std::string, int64_t> by_type;
      for (const AnomalyRecord& a : r.open) ++by_type[AnomalyTypeLabel(a.type)];
      out += Plural(open, "new open flag", "new open flags") + " (";
      bool first = true;
      for (const auto& entry : by_type) {
        out += (first ? "" : ", ") + std::to_string(entry.second) + " " + entry.first;
        first = false;
      }
      out += ")";
    }
    if (reopened > 0) out += std::string(open > 0 ? ", " : "") + std::to_string(reopened) + " re-opened";
  }
  if (r.reviewed_kept > 0) out += "; " + Plural(r.reviewed_kept, "review stands", "reviews stand");
  return out;
}

}  // namespace twinlabel
