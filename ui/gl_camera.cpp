#include "ui/gl_camera.h"

#include <stdexcept>

namespace twinlabel::ui {

Eigen::Matrix4d GlClipFromCam(const CameraModel& camera, double near_mm, double far_mm) {
  if (!(near_mm > 0) || !(far_mm > near_mm)) throw std::invalid_argument("GlClipFromCam: need 0 < near < far");
  // GL window x of pixel centre u is u + 0.5, so x_ndc = 2 (u + 0.5) / W - 1 with u = fx X/Z + cx; the same for
  // y without the usual flip, so image row v is framebuffer row v.
  const double w = camera.width, h = camera.height;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = 2.0 * camera.fx / w;
  m(0, 2) = (2.0 * camera.cx + 1.0) / w - 1.0;
  m(1, 1) = 2.0 * camera.fy / h;
  m(1, 2) = (2.0 * camera.cy + 1.0) / h - 1.0;
  m(2, 2) = (far_mm + near_mm) / (far_mm - near_mm);
  m(2, 3) = -2.0 * far_mm * near_mm / (far_mm - near_mm);
  m(3, 2) = 1.0;
  return m;
}

Eigen::Matrix4f GlClipFromTwin(const CameraModel& camera, const Rigid3& cam_from_twin, double near_mm,
                               double far_mm) {
  return (GlClipFromCam(camera, near_mm, far_mm) * cam_from_twin.ToMatrix4()).cast<float>();
}

Eigen::Vector2d PixelFromClip(const CameraModel& camera, const Eigen::Vector4d& clip) {
  const double x_ndc = clip.x() / clip.w(), y_ndc = clip.y() / clip.w();
  return {(x_ndc + 1.0) * 0.5 * camera.width - 0.5, (y_ndc + 1.0) * 0.5 * camera.height - 0.5};
}

}  // namespace twinlabel::ui
