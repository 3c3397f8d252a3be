#include "session/manipulation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "session/twin_view.h"

namespace twinlabel {

double ModifierScale(bool shift, bool ctrl) {
  if (shift && !ctrl) return 0.1;
  if (ctrl && !shift) return 10.0;
  return 1.0;
}

Eigen::Vector3d ArcballVector(const Eigen::Vector2d& pixel, const Eigen::Vector2d& center_px, double radius_px) {
  const double r = std::max(radius_px, 1e-9);
  const double x = (pixel.x() - center_px.x()) / r, y = (pixel.y() - center_px.y()) / r;
  const double d2 = x * x + y * y;
  if (d2 >= 1.0) return Eigen::Vector3d(x, y, 0.0).normalized();
  return Eigen::Vector3d(x, y, -std::sqrt(1.0 - d2));
}

Eigen::Quaterniond ArcballRotation(const Eigen::Vector2d& from_px, const Eigen::Vector2d& to_px,
                                   const Eigen::Vector2d& center_px, double radius_px, double scale) {
  const Eigen::Vector3d a = ArcballVector(from_px, center_px, radius_px);
  const Eigen::Vector3d b = ArcballVector(to_px, center_px, radius_px);
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(a, b);
  if (scale == 1.0) return q;
  Eigen::AngleAxisd aa(q);
  return Eigen::Quaterniond(Eigen::AngleAxisd(aa.angle() * scale, aa.axis()));
}

Rigid3 RotateAboutPivot(const Rigid3& cam_from_twin, const Eigen::Quaterniond& rotation_in_cam,
                        const Eigen::Vector3d& pivot_in_twin) {
  const Eigen::Vector3d pivot_in_cam = cam_from_twin * pivot_in_twin;
  const Eigen::Quaterniond q = (rotation_in_cam * cam_from_twin.rotation).normalized();
  const Eigen::Vector3d t = rotation_in_cam * (cam_from_twin.translation - pivot_in_cam) + pivot_in_cam;
  return Rigid3(q, t);
}

Rigid3 TranslateInImagePlane(const Rigid3& cam_from_twin, const CameraModel& camera,
                             const Eigen::Vector3d& grabbed_in_twin, const Eigen::Vector2d& target_px,
                             double scale) {
  const Eigen::Vector3d p = cam_from_twin * grabbed_in_twin;
  if (!(p.z() > 0)) return cam_from_twin;
  const Eigen::Vector3d target((target_px.x() - camera.cx) / camera.fx * p.z(),
                               (target_px.y() - camera.cy) / camera.fy * p.z(), p.z());
  return Rigid3(cam_from_twin.rotation, cam_from_twin.translation + scale * (target - p));
}

Rigid3 MoveAlongRay(const Rigid3& cam_from_twin, const Eigen::Vector3d& point_in_twin, double distance_mm,
                    double min_depth_mm) {
  const Eigen::Vector3d p = cam_from_twin * point_in_twin;
  const double norm = p.norm();
  if (!(p.z() > 0) || norm <= 0) return cam_from_twin;
  const Eigen::Vector3d dir = p / norm;
  double step = distance_mm;
  // Keep the point in front of the camera: its depth after the step is (norm + step) * dir.z.
  const double min_norm = min_depth_mm / dir.z();
  if (norm + step < min_norm) step = min_norm - norm;
  return Rigid3(cam_from_twin.rotation, cam_from_twin.translation + step * dir);
}

Rigid3 NudgeTranslation(const Rigid3& cam_from_twin, const Eigen::Vector3d& delta_in_cam_mm) {
  return Rigid3(cam_from_twin.rotation, cam_from_twin.translation + delta_in_cam_mm);
}

Rigid3 NudgeRotation(const Rigid3& cam_from_twin, const Eigen::Vector3d& axis_in_cam, double angle_rad,
                     const Eigen::Vector3d& pivot_in_twin) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle_rad, axis_in_cam.normalized()));
  return RotateAboutPivot(cam_from_twin, q, pivot_in_twin);
}

Eigen::Vector3d EulerDegreesFromRotation(const Eigen::Quaterniond& rotation) {
  const Eigen::Matrix3d R = rotation.normalized().toRotationMatrix();
  // R = Rz(c) Ry(b) Rx(a): R20 = -sin b, R21 = cos b sin a, R22 = cos b cos a, R10 = sin c cos b, R00 = cos c cos b.
  const double b = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double a, c;
  if (std::abs(std::cos(b)) > 1e-9) {
    a = std::atan2(R(2, 1), R(2, 2));
    c = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: put everything into a
    a = std::atan2(-R(1, 2), R(1, 1));
    c = 0.0;
  }
  return Eigen::Vector3d(a, b, c) * (180.0 / M_PI);
}

Eigen::Quaterniond RotationFromEulerDegrees(const Eigen::Vector3d& abc_deg) {
  const Eigen::Vector3d r = abc_deg * (M_PI / 180.0);
  return Eigen::Quaterniond(Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
      .normalized();
}

std::optional<TwinHit> PickTwin(const PatientTwin& twin, const Rigid3& cam_from_twin, const CameraModel& camera,
                                const Eigen::Vector2d& pixel) {
  // Ray in the twin frame: origin = camera centre, direction = the pinhole ray rotated back.
  const Rigid3 twin_from_cam = cam_from_twin.Inverse();
  const Eigen::Vector3d dir_cam =
      Eigen::Vector3d((pixel.x() - camera.cx) / camera.fx, (pixel.y() - camera.cy) / camera.fy, 1.0).normalized();
  const Eigen::Vector3d origin = twin_from_cam.translation;
  const Eigen::Vector3d dir = twin_from_cam.rotation * dir_cam;
  std::optional<TwinHit> best;
  double best_t = std::numeric_limits<double>::infinity();
  for (size_t s = 0; s < twin.structures.size(); ++s) {
    const TwinStructure& st = twin.structures[s];
    if (!st.visible) continue;
    const auto& pos = st.mesh.positions;
    for (size_t f = 0; f < st.mesh.faces.size(); ++f) {
      const auto& face = st.mesh.faces[f];
      const Eigen::Vector3d v0 = pos[face[0]].cast<double>();
      const Eigen::Vector3d e1 = pos[face[1]].cast<double>() - v0;
      const Eigen::Vector3d e2 = pos[face[2]].cast<double>() - v0;
      // Moller-Trumbore.
      const Eigen::Vector3d pvec = dir.cross(e2);
      const double det = e1.dot(pvec);
      if (std::abs(det) < 1e-14) continue;
      const double inv = 1.0 / det;
      const Eigen::Vector3d tvec = origin - v0;
      const double u = tvec.dot(pvec) * inv;
      if (u < 0 || u > 1) continue;
      const Eigen::Vector3d qvec = tvec.cross(e1);
      const double v = dir.dot(qvec) * inv;
      if (v < 0 || u + v > 1) continue;
      const double t = e2.dot(qvec) * inv;
      if (t <= 1e-9 || t >= best_t) continue;
      best_t = t;
      TwinHit hit;
      hit.structure = static_cast<int>(s);
      hit.face = static_cast<int>(f);
      hit.distance_mm = t;
      hit.point_in_twin = origin + t * dir;
      hit.point_in_cam = cam_from_twin * hit.point_in_twin;
      best = hit;
    }
  }
  return best;
}

Rigid3 FitView(const PatientTwin& twin, const Rigid3& cam_from_twin, const CameraModel& camera, double fill) {
  FitTwinOptions options;
  options.fill = std::clamp(fill, 0.05, 1.0);
  auto fit = FitTwin(twin, cam_from_twin.rotation, camera, options);
  return fit.ok() ? fit->cam_from_twin : cam_from_twin;
}

}  // namespace twinlabel
