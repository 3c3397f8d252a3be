#include "session/view_crop.h"

#include <algorithm>
#include <cmath>

namespace twinlabel {

std::optional<PixelBox> ProjectedTwinBox(const PatientTwin& twin, const Rigid3& cam_from_twin,
                                         const CameraModel& pinhole, size_t max_points) {
  size_t total = 0;
  for (const TwinStructure& s : twin.structures)
    if (s.visible) total += s.mesh.positions.size();
  if (total == 0) return std::nullopt;
  const size_t stride = std::max<size_t>(1, total / std::max<size_t>(max_points, 1));
  PixelBox box{1e300, 1e300, -1e300, -1e300};
  bool any = false;
  for (const TwinStructure& s : twin.structures) {
    if (!s.visible) continue;
    for (size_t i = 0; i < s.mesh.positions.size(); i += stride) {
      const Eigen::Vector3d p = cam_from_twin * s.mesh.positions[i].cast<double>();
      if (p.z() <= 1e-6) continue;
      const Eigen::Vector2d px = pinhole.ProjectPinhole(p);
      if (!std::isfinite(px.x()) || !std::isfinite(px.y())) continue;
      box.x0 = std::min(box.x0, px.x());
      box.y0 = std::min(box.y0, px.y());
      box.x1 = std::max(box.x1, px.x());
      box.y1 = std::max(box.y1, px.y());
      any = true;
    }
  }
  if (!any) return std::nullopt;
  box.x0 = std::max(box.x0, -0.5);
  box.y0 = std::max(box.y0, -0.5);
  box.x1 = std::min(box.x1, pinhole.width - 0.5);
  box.y1 = std::min(box.y1, pinhole.height - 0.5);
  if (box.x1 <= box.x0 || box.y1 <= box.y0) return std::nullopt;
  return box;
}

ViewFit FitBoxInCanvas(const PixelBox& box, float canvas_w, float canvas_h, double margin, float max_zoom) {
  const double w = (box.x1 - box.x0) * (1 + 2 * margin), h = (box.y1 - box.y0) * (1 + 2 * margin);
  ViewFit fit;
  fit.zoom = static_cast<float>(std::min({canvas_w / std::max(w, 1.0), canvas_h / std::max(h, 1.0),
                                          static_cast<double>(max_zoom)}));
  // Pixel centres sit at (u + 0.5) * zoom from the image corner (viewport_panel.cpp).
  const double cu = 0.5 * (box.x0 + box.x1) + 0.5, cv = 0.5 * (box.y0 + box.y1) + 0.5;
  fit.pan_x = static_cast<float>(std::floor(canvas_w * 0.5 - cu * fit.zoom));
  fit.pan_y = static_cast<float>(std::floor(canvas_h * 0.5 - cv * fit.zoom));
  return fit;
}

}  // namespace twinlabel
