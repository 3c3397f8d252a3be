#pragma once
// BOP per-object image statistics computed with the core rasterizer: bbox_obj of the whole silhouette (it may
// extend beyond the image), bbox_visib, pixel counts and the visible fraction.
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
