#pragma once
// AR review video of a sequence: each frame undistorted, the twin overlay at that frame's pose burned in, with
// frame number, provenance and quality, and a red banner on frames under open anomaly flags. H.264.
#include <map>
#include <string>
#include <vector>

#include "core/job.h"
#include "labelling/overlay_compositor.h"
#include "labelling/project_store.h"

namespace twinlabel {

struct ReviewRenderOptions {
  std::string out_path;
  int64_t first = 0;
  int64_t last = -1;            // -1 = the last frame
  std::vector<std::string> structures;  // names to draw; empty = the visible ones
  OverlayStyle style;
  // Each structure by its own silhouette, so internal ones show through the parenchyma (labelling/
  // see_through_overlay.h); false: only what the depth test leaves (the overlay before issue 22).
  bool see_through = true;
  // Opacity per structure name (0-1), replacing the twin's; multiplied by style.opacity_scale like the twin's.
  std::map<std::string, float> opacity;
  bool observed_contours = true;  // draw the frame's observed contours
  bool legend = true;             // structure colours and opacities at the bottom right
  int crf = 20;
  bool Check() const { return !out_path.empty() && first >= 0 && (last < 0 || last >= first) && crf >= 0 && crf <= 51; }
};

struct ReviewRenderResult {
  int64_t frames = 0;
  int64_t frames_with_pose = 0;
  int64_t frames_flagged = 0;
};

StatusOr<ReviewRenderResult> RenderReviewVideo(const ProjectStore& store, const SequenceRecord& sequence,
                                               const ReviewRenderOptions& options, Job& job);

}  // namespace twinlabel
