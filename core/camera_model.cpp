#include "core/camera_model.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace twinlabel {

StatusOr<CameraModel> CameraModel::FromK(const Eigen::Matrix3d& K, int width, int height,
                                         const std::vector<double>& dist) {
  CameraModel cam;
  cam.width = width;
  cam.height = height;
  cam.fx = K(0, 0);
  cam.fy = K(1, 1);
  cam.cx = K(0, 2);
  cam.cy = K(1, 2);
  if (std::abs(K(0, 1)) > 1e-9) return Status::Error("camera matrix has a skew term, which is not supported");
  if (!K.allFinite()) return Status::Error("camera matrix has non-finite entries");
  if (std::abs(K(1, 0)) > 1e-9 || std::abs(K(2, 0)) > 1e-12 || std::abs(K(2, 1)) > 1e-12 ||
      std::abs(K(2, 2) - 1.0) > 1e-9)
    return Status::Error("camera matrix must have the form [fx 0 cx; 0 fy cy; 0 0 1]");
  if (dist.size() != 0 && dist.size() != 4 && dist.size() != 5 && dist.size() != 8)
    return Status::Error("distortion must have 0, 4, 5 or 8 coefficients, got " + std::to_string(dist.size()));
  cam.num_dist = static_cast<int>(dist.size());
  for (size_t i = 0; i < dist.size(); ++i) cam.dist[i] = dist[i];
  if (Status s = cam.Validate(); !s.ok()) return s;
  return cam;
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

std::vector<double> CameraModel::Distortion() const { return {dist.begin(), dist.begin() + num_dist}; }

bool CameraModel::HasDistortion() const {
  for (int i = 0; i < num_dist; ++i)
    if (dist[i] != 0.0) return true;
  return false;
}

Status CameraModel::Validate() const {
  if (width <= 0 || height <= 0) return Status::Error("image size must be positive");
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy))
    return Status::Error("focal lengths must be positive and finite");
  if (!std::isfinite(cx) || !std::isfinite(cy)) return Status::Error("principal point is not finite");
  if (num_dist != 0 && num_dist != 4 && num_dist != 5 && num_dist != 8)
    return Status::Error("distortion must have 0, 4, 5 or 8 coefficients");
  for (double d : dist)
    if (!std::isfinite(d)) return Status::Error("distortion coefficient is not finite");
  return Status::Ok();
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xy) const {
  if (num_dist == 0) return xy;
  const double x = xy.x(), y = xy.y();
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double k4 = dist[5], k5 = dist[6], k6 = dist[7];
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& xy_distorted) const {
  if (num_dist == 0) return xy_distorted;
  auto residual = [&](const Eigen::Vector2d& xy) { return (Distort(xy) - xy_distorted).norm(); };
  // Fixed-point start (as OpenCV's undistortPoints), keeping the best iterate: it diverges for strong lenses far
  // from the centre.
  Eigen::Vector2d best = xy_distorted;
  double best_residual = residual(best);
  Eigen::Vector2d xy = xy_distorted;
  for (int i = 0; i < 10; ++i) {
    xy += xy_distorted - Distort(xy);
    if (!xy.allFinite()) break;
    const double r = residual(xy);
    if (r < best_residual) {
      best = xy;
      best_residual = r;
    }
  }
  // Gauss-Newton with a numerical Jacobian and step halving from the best start.
  xy = best;
  for (int i = 0; i < 30 && best_residual > 1e-15; ++i) {
    const Eigen::Vector2d r = Distort(xy) - xy_distorted;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (Distort(xy + Eigen::Vector2d(h, 0)) - Distort(xy - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (Distort(xy + Eigen::Vector2d(0, h)) - Distort(xy - Eigen::Vector2d(0, h))) / (2 * h);
    if (!(std::abs(J.determinant()) > 1e-12)) break;
    const Eigen::Vector2d step = J.inverse() * r;
    bool improved = false;
    for (double t = 1.0; t > 1e-4; t *= 0.5) {
      const Eigen::Vector2d candidate = xy - t * step;
      const double rc = residual(candidate);
      if (rc < best_residual) {
        xy = candidate;
        best_residual = rc;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  // No pre-image, or one on a folded branch of the model (radial factor <= 0 or a mirror-imaging Jacobian): the
  // point lies beyond the radius where the lens model stops being monotonic.
  const Eigen::Vector2d nan = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (!(best_residual < 1e-9)) return nan;
  const double r2 = xy.squaredNorm(), r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + dist[0] * r2 + dist[1] * r4 + dist[4] * r6) / (1 + dist[5] * r2 + dist[6] * r4 + dist[7] * r6);
  const double h = 1e-7;
  Eigen::Matrix2d J;
  J.col(0) = (Distort(xy + Eigen::Vector2d(h, 0)) - Distort(xy - Eigen::Vector2d(h, 0))) / (2 * h);
  J.col(1) = (Distort(xy + Eigen::Vector2d(0, h)) - Distort(xy - Eigen::Vector2d(0, h))) / (2 * h);
  if (!(radial > 0) || !(J.determinant() > 0)) return nan;
  return xy;
}

Eigen::Vector2d CameraModel::Project(const Eigen::Vector3d& p_in_cam) const {
  if (!(p_in_cam.z() > 0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Vector2d d = Distort(Eigen::Vector2d(p_in_cam.x() / p_in_cam.z(), p_in_cam.y() / p_in_cam.z()));
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector2d CameraModel::ProjectPinhole(const Eigen::Vector3d& p_in_cam) const {
  if (!(p_in_cam.z() > 0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return {fx * p_in_cam.x() / p_in_cam.z() + cx, fy * p_in_cam.y() / p_in_cam.z() + cy};
}

Eigen::Vector3d CameraModel::UnprojectRay(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xy = Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy));
  return {xy.x(), xy.y(), 1.0};
}

Eigen::Vector3d CameraModel::Unproject(const Eigen::Vector2d& pixel, double depth) const {
  return UnprojectRay(pixel) * depth;
}

Eigen::Vector2d CameraModel::UndistortPixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d ray = UnprojectRay(pixel);
  return {fx * ray.x() + cx, fy * ray.y() + cy};
}

CameraModel CameraModel::WithoutDistortion() const {
  CameraModel out = *this;
  out.dist.fill(0.0);
  out.num_dist = 0;
  return out;
}

CameraModel CameraModel::Scaled(double sx, double sy) const {
  CameraModel out = *this;
  out.width = static_cast<int>(std::lround(width * sx));
  out.height = static_cast<int>(std::lround(height * sy));
  out.fx = fx * sx;
  out.fy = fy * sy;
  // Pixel centres at integers: the image edge is at -0.5, so scale about it.
  out.cx = (cx + 0.5) * sx - 0.5;
  out.cy = (cy + 0.5) * sy - 0.5;
  return out;
}

CameraModel CameraModel::Cropped(int x0, int y0, int crop_width, int crop_height) const {
  CameraModel out = *this;
  out.width = crop_width;
  out.height = crop_height;
  out.cx = cx - x0;
  out.cy = cy - y0;
  return out;
}

Eigen::Matrix3d StandardisationWarp(const Eigen::Matrix3d& K_default, const Eigen::Matrix3d& K_real) {
  return K_default * K_real.inverse();
}

}  // namespace twinlabel
