#include "tracking/template_refiner.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

namespace twinlabel {
namespace {

// Bilinear sample of a CV_8U image; false outside (with a one-pixel border).
inline bool Sample(const cv::Mat& image, double x, double y, double* value) {
  if (!(x >= 0.0 && y >= 0.0 && x < image.cols - 1.0 && y < image.rows - 1.0)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const uint8_t* r0 = image.ptr<uint8_t>(y0) + x0;
  const uint8_t* r1 = image.ptr<uint8_t>(y0 + 1) + x0;
  *value = (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
  return true;
}

// Maps a raw pixel of the current image to the raw pixel of the reference image that sees the same point of
// the tangent plane (point, normal) of the twin.
std::optional<Eigen::Vector2d> MapToReference(const Eigen::Vector2d& raw, const Eigen::Vector3d& point_cam,
                                              const Eigen::Vector3d& normal_cam, const Rigid3& ref_from_cam,
                                              const CameraModel& camera) {
  const Eigen::Vector3d ray = camera.UnprojectRay(raw);
  const double denom = normal_cam.dot(ray);
  if (std::abs(denom) < 1e-9) return std::nullopt;
  const double t = normal_cam.dot(point_cam) / denom;
  if (!(t > 0)) return std::nullopt;
  const Eigen::Vector3d p_ref = ref_from_cam * (t * ray);
  if (!(p_ref.z() > 0)) return std::nullopt;
  const Eigen::Vector2d out = camera.Project(p_ref);
  if (!out.allFinite()) return std::nullopt;
  return out;
}

}  // namespace

bool TemplateRefineOptions::Check() const {
  return half_size >= 2 && max_iterations >= 1 && epsilon_px > 0 && max_shift_px > 0 && min_ncc >= -1 &&
         min_ncc <= 1;
}

std::optional<Eigen::Vector2d> RefineAgainstTemplate(const cv::Mat& grey, const Eigen::Vector2d& start,
                                                     const FeatureTemplate& tmpl, const Eigen::Vector3d& p_in_twin,
                                                     const Rigid3& cam_from_twin, const CameraModel& camera,
                                                     const TemplateRefineOptions& options, double* contrast_out) {
  if (!tmpl.image || tmpl.image->empty()) return std::nullopt;
  const Eigen::Vector3d point_cam = cam_from_twin * p_in_twin;
  const Eigen::Vector3d normal_cam = cam_from_twin.rotation * tmpl.normal_in_twin;
  const Rigid3 ref_from_cam = tmpl.cam_from_twin * cam_from_twin.Inverse();
  // Jacobian of the current -> reference mapping at the point's current projection, by finite differences.
  const Eigen::Vector2d c = camera.Project(point_cam);
  if (!c.allFinite()) return std::nullopt;
  constexpr double kStep = 3.0;
  const auto m0 = MapToReference(c, point_cam, normal_cam, ref_from_cam, camera);
  const auto mx = MapToReference(c + Eigen::Vector2d(kStep, 0), point_cam, normal_cam, ref_from_cam, camera);
  const auto my = MapToReference(c + Eigen::Vector2d(0, kStep), point_cam, normal_cam, ref_from_cam, camera);
  if (!m0 || !mx || !my) return std::nullopt;
  Eigen::Matrix2d J;
  J.col(0) = (*mx - *m0) / kStep;
  J.col(1) = (*my - *m0) / kStep;
  if (!(std::abs(J.determinant()) > 0.05) || !J.allFinite()) return std::nullopt;  // grazing or degenerate

  // Template T(d) = Ref(pixel + J d) on a grid with a one-pixel margin for gradients.
  const int r = options.half_size;
  const int side = 2 * r + 3;
  std::vector<double> T(static_cast<size_t>(side * side));
  for (int v = 0; v < side; ++v) {
    for (int u = 0; u < side; ++u) {
      const Eigen::Vector2d d(u - r - 1, v - r - 1);
      const Eigen::Vector2d q = tmpl.pixel + J * d;
      if (!Sample(*tmpl.image, q.x(), q.y(), &T[static_cast<size_t>(v * side + u)])) return std::nullopt;
    }
  }
  const int n = (2 * r + 1) * (2 * r + 1);
  std::vector<double> tv(static_cast<size_t>(n)), gx(static_cast<size_t>(n)), gy(static_cast<size_t>(n));
  double t_mean = 0;
  {
    int k = 0;
    for (int v = 1; v < side - 1; ++v) {
      for (int u = 1; u < side - 1; ++u, ++k) {
        tv[k] = T[static_cast<size_t>(v * side + u)];
        gx[k] = 0.5 * (T[static_cast<size_t>(v * side + u + 1)] - T[static_cast<size_t>(v * side + u - 1)]);
        gy[k] = 0.5 * (T[static_cast<size_t>((v + 1) * side + u)] - T[static_cast<size_t>((v - 1) * side + u)]);
        t_mean += tv[k];
      }
    }
  }
  t_mean /= n;
  double t_var = 0;
  for (int k = 0; k < n; ++k) t_var += (tv[k] - t_mean) * (tv[k] - t_mean);
  if (t_var < 1e-6 * n) return std::nullopt;  // flat template
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  for (int k = 0; k < n; ++k) {
    H(0, 0) += gx[k] * gx[k];
    H(0, 1) += gx[k] * gy[k];
    H(1, 1) += gy[k] * gy[k];
  }
  H(1, 0) = H(0, 1);
  if (!(H.determinant() > 1e-9)) return std::nullopt;
  const Eigen::Matrix2d H_inv = H.inverse();

  // Illumination model: I(x + d) = gain * T(d) + bias + slope . d, fitted every iteration, so that shading that
  // changes across the patch with the viewpoint does not pull the point. Its normal matrix depends on the
  // template only, so it is factored once; each iteration only samples the image and solves.
  std::vector<double> tc(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) tc[k] = tv[k] - t_mean;
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  {
    int k = 0;
    for (int dv = -r; dv <= r; ++dv) {
      for (int du = -r; du <= r; ++du, ++k) {
        const Eigen::Vector4d a(tc[k], 1.0, du, dv);
        A += a * a.transpose();
      }
    }
  }
  const Eigen::LDLT<Eigen::Matrix4d> A_ldlt(A);
  Eigen::Vector2d x = start;
  std::vector<double> iv(static_cast<size_t>(n));
  double ncc = -1, gain = 0, level = 0;
  for (int it = 0; it < options.max_iterations; ++it) {
    // The patch is x + integer offsets: one set of bilinear weights serves every pixel. Any pixel outside the
    // image (with a one-pixel border) ends the refinement, as a per-pixel check would.
    if (!(x.x() - r >= 0.0 && x.y() - r >= 0.0 && x.x() + r < grey.cols - 1.0 && x.y() + r < grey.rows - 1.0))
      return std::nullopt;
    const int x0 = static_cast<int>(std::floor(x.x())), y0 = static_cast<int>(std::floor(x.y()));
    const double ax = x.x() - x0, ay = x.y() - y0;
    const double w00 = (1 - ay) * (1 - ax), w01 = (1 - ay) * ax, w10 = ay * (1 - ax), w11 = ay * ax;
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    int k = 0;
    for (int dv = -r; dv <= r; ++dv) {
      const uint8_t* r0 = grey.ptr<uint8_t>(y0 + dv) + x0;
      const uint8_t* r1 = grey.ptr<uint8_t>(y0 + dv + 1) + x0;
      double row_sum = 0, row_t = 0, row_u = 0;
      for (int du = -r; du <= r; ++du, ++k) {
        const double value = w00 * r0[du] + w01 * r0[du + 1] + w10 * r1[du] + w11 * r1[du + 1];
        iv[k] = value;
        row_t += tc[k] * value;
        row_sum += value;
        row_u += du * value;
      }
      rhs[0] += row_t;
      rhs[1] += row_sum;
      rhs[2] += row_u;
      rhs[3] += dv * row_sum;
    }
    const Eigen::Vector4d m = A_ldlt.solve(rhs);
    gain = m[0];
    level = m[1];
    if (!(gain > 1e-3) || !m.allFinite()) return std::nullopt;
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    double cov = 0, i_var = 0;
    k = 0;
    for (int dv = -r; dv <= r; ++dv) {
      for (int du = -r; du <= r; ++du, ++k) {
        const double corrected = iv[k] - m[1] - m[2] * du - m[3] * dv;  // image with the illumination removed
        const double e = corrected / gain - tc[k];
        b.x() += gx[k] * e;
        b.y() += gy[k] * e;
        cov += corrected * tc[k];
        i_var += corrected * corrected;
      }
    }
    if (i_var < 1e-9) return std::nullopt;
    ncc = cov / std::sqrt(i_var * t_var);
    const Eigen::Vector2d delta = H_inv * b;
    x -= delta;
    if ((x - start).norm() > options.max_shift_px) return std::nullopt;
    if (delta.norm() < options.epsilon_px) break;
  }
  if (ncc < options.min_ncc) return std::nullopt;
  // Texture contrast relative to brightness, against the template's: 1 under any change of illumination or
  // exposure (the patch scales as a whole), below 1 where a haze adds light of its own or blur flattens the texture.
  if (contrast_out) *contrast_out = level > 1e-3 && t_mean > 1e-3 ? gain * t_mean / level : 0.0;
  return x;
}

}  // namespace twinlabel
