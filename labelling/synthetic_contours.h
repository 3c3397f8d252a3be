#pragma once
// Observed contours for synthetic scenes with exact ground truth (`twinlabel synth --observed-contours`): the
// outline of chosen structures projected at the true pose of chosen frames (tracking/contour_metrics.h, rendered
// finer than the metric renders it), optionally perturbed by pixel noise or partly hidden, stored as an expert's
// contours would be.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "labelling/project_store.h"

namespace twinlabel {

struct SyntheticContourOptions {
  // Structures outlined, by name; empty = the parenchyma and the first tumour of the twin (those present).
  std::vector<std::string> structures;
  // Standard deviation (px) of independent Gaussian noise added to each point's x and y; 0 = exact.
  double noise_px = 0.0;
  uint32_t seed = 1;
  // Supersampling of the outline rendering (finer than the metric's default, so the two do not share their grid).
  int supersample = 8;
  // Points are kept about this far apart along the outline (px), as a person clicking a polygon would.
  double spacing_px = 3.0;
  // Share of each outline left out (0 = whole, closed contours): the rest is stored as one open polyline from a
  // random start, as an expert marks only the part of a margin that is visible (the rest behind fat, an instrument).
  double hidden_fraction = 0.0;
  bool Check() const {
    return noise_px >= 0 && supersample >= 1 && supersample <= 16 && spacing_px > 0 && hidden_fraction >= 0 &&
           hidden_fraction <= 0.9;
  }
};

struct SyntheticContourResult {
  int64_t stored = 0;
  int64_t not_in_view = 0;  // (frame, structure) pairs where the structure was not in the image
};

// Stores, in one transaction, one closed contour per connected outline region of each structure on each frame of
// `cam_from_twin_by_frame` (the sequence's twin and camera as the project loads them). Fails on an unknown
// structure name or a store error (nothing is then stored).
StatusOr<SyntheticContourResult> StoreSyntheticContours(ProjectStore& store, const SequenceRecord& sequence,
                                                        const std::map<int64_t, Rigid3>& cam_from_twin_by_frame,
                                                        const SyntheticContourOptions& options = {});

}  // namespace twinlabel
