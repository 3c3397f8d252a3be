#pragma once
// conditions.json of a synthetic scene: per decoded frame, the truth of what it shows, for scoring loss
// detection and re-acquisition against exact ground truth. Written by WriteSynthScene for every scene.
//
// { "format": "twinlabel-synth-conditions", "version": 1, "fps": 60, "width": 640, "height": 512,
//   "min_visible_fraction": 0.01, "dense_smoke": 0.85, "degradations": ["black", ...],
//   "overlay": [{"name": "title", "box": [x, y, w, h], "static": true}, ...],      // [] without overlay
//   "frames": [{"index": 0, "visible": true, "twin_fraction": 0.21, "conditions": ["smoke", "blur"],
//               "duplicate_of": -1, "shown_frame": 0, "smoke_density": 0.4, "blur_px": 0, "blur_angle_rad": 0,
//               "gain": 1.0, "pan_rad": 0}, ...] }
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "assets/synth_overlay.h"
#include "core/status.h"

namespace twinlabel {

// The truth about one decoded frame.
struct SynthFrameConditions {
  int64_t index = 0;
  // False when the organ cannot be seen: black or blank frame, dense smoke, or twin_fraction below the
  // threshold (out of view).
  bool visible = true;
  // Share of the image's pixels where the twin is the nearest surface (of the image this frame shows; image
  // effects do not change it).
  double twin_fraction = 0;
  // Active conditions: the degradation names of synth_degrade.h (black, blank, smoke, speculars, blur, exposure,
  // flicker, overlay, duplicates, leave-view) and "out-of-view" when twin_fraction is below the threshold.
  std::vector<std::string> conditions;
  int64_t duplicate_of = -1;  // the decoded frame this one repeats (index - 1), -1 when not a duplicate
  int64_t shown_frame = 0;    // the scene frame whose image and pose this frame shows
  double smoke_density = 0;   // 0-1
  double blur_px = 0;         // motion-blur kernel length (px), 0 = none
  double blur_angle_rad = 0;
  double gain = 1.0;          // exposure gain (steps and flicker)
  double pan_rad = 0;         // camera excursion angle away from the normal path

  bool Has(const std::string& condition) const;
};

struct SynthConditions {
  double fps = 0;
  int width = 0;
  int height = 0;
  double min_visible_fraction = 0.01;
  double dense_smoke = 0.85;
  std::vector<std::string> degradations;  // enabled kinds
  std::vector<SynthOverlayBox> overlay;   // empty without the overlay
  std::vector<SynthFrameConditions> frames;
};

StatusOr<SynthConditions> ReadSynthConditions(const std::string& path);
Status WriteSynthConditions(const std::string& path, const SynthConditions& conditions);

}  // namespace twinlabel
