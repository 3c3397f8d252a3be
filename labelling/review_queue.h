#pragma once
// The review queue: the anomaly flags of a sequence in the order an expert walks them (by first frame, then
// severity), with "next / previous flag from this frame" for the N / Shift+N shortcuts.
#include <cstdint>
#include <optional>
#include <vector>

#include "labelling/project_types.h"

namespace twinlabel {

struct ReviewFilter {
  bool open_only = true;  // skip flags already accepted, fixed or excluded
  double min_severity = 0.0;
};

// The flags passing the filter, sorted by first frame, then by severity (highest first).
std::vector<AnomalyRecord> ReviewQueue(const std::vector<AnomalyRecord>& flags, const ReviewFilter& filter = {});

// The first queued flag starting after `frame` (forward) or the last starting before it (backward), wrapping
// around the sequence; nullopt when the queue is empty. A flag starting at `frame` itself is skipped so that
// repeated presses walk the queue.
std::optional<AnomalyRecord> NextFlag(const std::vector<AnomalyRecord>& queue, int64_t frame, bool forward);

// The queued flags covering `frame` (first <= frame <= last).
std::vector<AnomalyRecord> FlagsAt(const std::vector<AnomalyRecord>& queue, int64_t frame);

}  // namespace twinlabel
