#pragma once
// Where a new keyframe would help most: low tracking confidence, large forward/backward disagreement, long
// intervals between keyframes. Ranked so "go to next suggestion" walks the list.
#include <cstdint>
#include <string>
#include <vector>

#include "labelling/anomaly_detection.h"

namespace twinlabel {

struct KeyframeSuggestion {
  int64_t frame = 0;
  double score = 0;       // higher = more useful; comparable within one call
  std::string reason;     // "long_interval", "low_confidence", "track_disagreement", "unlabelled"
};

struct SuggestionOptions {
  int max_suggestions = 20;
  // Intervals longer than this (frames) get a suggestion at their middle, scored by length / this.
  int64_t preferred_interval = 300;
  // Suggestions closer than this to a keyframe or to a better suggestion are dropped.
  int64_t min_spacing = 30;
  AnomalyOptions thresholds;  // disagreement and weak-tracking limits used to normalise scores
  bool Check() const { return max_suggestions > 0 && preferred_interval > 0 && min_spacing >= 0; }
};

// Ranks candidate frames of one sequence of `frame_count` frames, given its pose samples (keyframes marked).
std::vector<KeyframeSuggestion> SuggestKeyframes(const std::vector<PoseSample>& samples, int64_t frame_count,
                                                 const SuggestionOptions& options = {});

}  // namespace twinlabel
