#include "labelling/bop_gt_info.h"

#include <algorithm>
#include <limits>

namespace twinlabel {
namespace {

std::array<int, 4> BoxOf(const std::vector<uint8_t>& mask, int width, int height, int x_offset, int y_offset) {
  int x0 = std::numeric_limits<int>::max(), y0 = x0, x1 = std::numeric_limits<int>::min(), y1 = x1;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (mask[static_cast<size_t>(y) * width + x]) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (x1 < x0) return {-1, -1, -1, -1};
  return {x0 - x_offset, y0 - y_offset, x1 - x0, y1 - y0};
}

bool TouchesBorder(const std::vector<uint8_t>& mask, int width, int height) {
  for (int x = 0; x < width; ++x)
    if (mask[x] || mask[static_cast<size_t>(height - 1) * width + x]) return true;
  for (int y = 0; y < height; ++y)
    if (mask[static_cast<size_t>(y) * width] || mask[static_cast<size_t>(y) * width + width - 1]) return true;
  return false;
}

}  // namespace

BopObjectMasks ComputeBopObject(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                                const std::vector<int>& structures, const RasterImage& scene) {
  BopObjectMasks out;
  const size_t n = static_cast<size_t>(camera.width) * camera.height;
  RasterOptions options;
  options.structures = structures;
  const std::vector<float> alone = RenderDepth(camera, cam_from_twin, twin, options);
  out.mask.assign(n, 0);
  out.mask_visib.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (std::isfinite(alone[i])) out.mask[i] = 255;
    const int sid = scene.structure_id[i];
    if (sid >= 0 && std::find(structures.begin(), structures.end(), sid) != structures.end()) out.mask_visib[i] = 255;
  }
  BopGtInfo& info = out.info;
  const int in_image = static_cast<int>(std::count(out.mask.begin(), out.mask.end(), 255));
  info.px_count_valid = in_image;  // no depth sensor: every silhouette pixel inside the image counts as valid
  info.px_count_visib = static_cast<int>(std::count(out.mask_visib.begin(), out.mask_visib.end(), 255));
  info.bbox_visib = BoxOf(out.mask_visib, camera.width, camera.height, 0, 0);
  if (!TouchesBorder(out.mask, camera.width, camera.height)) {
    info.px_count_all = in_image;
    info.bbox_obj = BoxOf(out.mask, camera.width, camera.height, 0, 0);
  } else {
    // The silhouette leaves the image: render it on a canvas three times as large, centred on the image, as the
    // BOP toolkit's calc_gt_info does; px_count_all and bbox_obj then include the part outside the image.
    CameraModel large = camera.WithoutDistortion();
    large.width = 3 * camera.width;
    large.height = 3 * camera.height;
    large.cx += camera.width;
    large.cy += camera.height;
    const std::vector<float> depth = RenderDepth(large, cam_from_twin, twin, options);
    std::vector<uint8_t> mask(depth.size());
    for (size_t i = 0; i < depth.size(); ++i) mask[i] = std::isfinite(depth[i]) ? 255 : 0;
    // The large canvas contains the image exactly, so it never counts fewer pixels (rasterizer ties aside).
    info.px_count_all = std::max(in_image, static_cast<int>(std::count(mask.begin(), mask.end(), 255)));
    info.bbox_obj = BoxOf(mask, large.width, large.height, camera.width, camera.height);
  }
  info.visib_fract = info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
  return out;
}

}  // namespace twinlabel
