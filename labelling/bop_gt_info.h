#pragma once
// BOP per-object image statistics computed with the core rasterizer, as the BOP toolkit's calc_gt_info defines them:
// bbox_obj and px_count_all of the whole silhouette (on a canvas three times the image size, so a cut-off organ
// counts its part outside the image and visib_fract < 1), px_count_valid of the silhouette inside the image (no
// depth sensor: every such pixel is valid), bbox_visib and px_count_visib of the visible part.
#include <vector>

#include "assets/bop_format.h"
#include "core/rasterizer.h"

namespace twinlabel {

struct BopObjectMasks {
  BopGtInfo info;
  std::vector<uint8_t> mask;        // full silhouette inside the image, 0/255
  std::vector<uint8_t> mask_visib;  // visible part, 0/255
};

// Statistics of the object made of `structures` (indices into the twin; all of them = one merged object) given
// the full rendering `scene` of every exported structure. bbox = [x, y, x_max - x_min, y_max - y_min] as the
// BOP toolkit computes it.
BopObjectMasks ComputeBopObject(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                                const std::vector<int>& structures, const RasterImage& scene);

}  // namespace twinlabel
