#include "labelling/review_queue.h"

#include <algorithm>

namespace twinlabel {

std::vector<AnomalyRecord> ReviewQueue(const std::vector<AnomalyRecord>& flags, const ReviewFilter& filter) {
  std::vector<AnomalyRecord> out;
  for (const AnomalyRecord& a : flags) {
    if (filter.open_only && a.review != ReviewState::kOpen) continue;
    if (a.severity < filter.min_severity) continue;
    out.push_back(a);
  }
  std::stable_sort(out.begin(), out.end(), [](const AnomalyRecord& a, const AnomalyRecord& b) {
    if (a.first != b.first) return a.first < b.first;
    return a.severity > b.severity;
  });
  return out;
}

std::optional<AnomalyRecord> NextFlag(const std::vector<AnomalyRecord>& queue, int64_t frame, bool forward) {
  if (queue.empty()) return std::nullopt;
  if (forward) {
    for (const AnomalyRecord& a : queue)
      if (a.first > frame) return a;
    return queue.front();
  }
  for (auto it = queue.rbegin(); it != queue.rend(); ++it)
    if (it->first < frame) return *it;
  return queue.back();
}

std::vector<AnomalyRecord> FlagsAt(const std::vector<AnomalyRecord>& queue, int64_t frame) {
  std::vector<AnomalyRecord> out;
  for (const AnomalyRecord& a : queue)
    if (a.first <= frame && frame <= a.last) out.push_back(a);
  return out;
}

}  // namespace twinlabel
