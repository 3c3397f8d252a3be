#include "tracking/landmark_registration.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>

#include "tracking/pnp_pose.h"

namespace twinlabel {
namespace {

bool AllFinite(const std::vector<Eigen::Vector3d>& v) {
  return std::all_of(v.begin(), v.end(), [](const Eigen::Vector3d& p) { return p.allFinite(); });
}

void Summarise(const std::vector<double>& residuals, double* rms, double* max) {
  double sum = 0;
  *max = 0;
  for (double r : residuals) sum += r * r, *max = std::max(*max, r);
  *rms = residuals.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(residuals.size()));
}

}  // namespace

Rigid3 FitPointPairs(std::span<const Eigen::Vector3d> source, std::span<const Eigen::Vector3d> target,
                     bool estimate_scale, double* scale) {
  const double n = static_cast<double>(source.size());
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), mt = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < source.size(); ++i) ms += source[i], mt += target[i];
  ms /= n;
  mt /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double source_var = 0;
  for (size_t i = 0; i < source.size(); ++i) {
    const Eigen::Vector3d a = source[i] - ms;
    H += a * (target[i] - mt).transpose();
    source_var += a.squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1, 1, 1);
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d.z() = -1;
  const Eigen::Matrix3d R = svd.matrixV() * d.asDiagonal() * svd.matrixU().transpose();
  const double s = estimate_scale && source_var > 0 ? svd.singularValues().dot(d) / source_var : 1.0;
  if (scale) *scale = s;
  return Rigid3(OrthonormaliseRotation(R), mt - s * R * ms);
}

double PlanarSpread(std::span<const Eigen::Vector3d> points) {
  if (points.size() < 2) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : points) C += (p - mean) * (p - mean).transpose();
  // Singular values of the centred point matrix are the square roots of C's eigenvalues.
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(C).singularValues().cwiseMax(0).cwiseSqrt();
  return sv(0) > 0 ? sv(1) / sv(0) : 0.0;
}

StatusOr<PointPairRegistrationResult> RegisterPointPairs(const std::vector<Eigen::Vector3d>& source,
                                                         const std::vector<Eigen::Vector3d>& target,
                                                         const PointPairRegistrationOptions& options) {
  if (!options.Check()) return Status::Error("landmark options: collinear_tolerance must be in [0, 1)");
  if (source.size() != target.size())
    return Status::Error("landmark pairs: " + std::to_string(source.size()) + " source points but " +
                         std::to_string(target.size()) + " target points");
  if (source.size() < 3)
    return Status::Error("3D landmark registration needs at least 3 pairs (got " + std::to_string(source.size()) + ")");
  if (!AllFinite(source) || !AllFinite(target))
    return Status::Error("landmark pairs contain NaN or infinite coordinates");
  if (PlanarSpread(source) <= options.collinear_tolerance || PlanarSpread(target) <= options.collinear_tolerance)
    return Status::Error("landmarks are collinear (or coincide): the rotation about their line is undetermined; "
                         "add a landmark off that line");
  PointPairRegistrationResult result;
  result.target_from_source = FitPointPairs(source, target, options.estimate_scale, &result.scale);
  if (!result.target_from_source.IsValid() || !std::isfinite(result.scale) || result.scale <= 0)
    return Status::Error("landmark registration is degenerate");
  const Eigen::Matrix3d R = result.target_from_source.RotationMatrix();
  for (size_t i = 0; i < source.size(); ++i)
    result.residuals_mm.push_back(
        (result.scale * (R * source[i]) + result.target_from_source.translation - target[i]).norm());
  Summarise(result.residuals_mm, &result.fre_mm, &result.max_residual_mm);
  return result;
}

StatusOr<PixelPointRegistrationResult> RegisterPixelPoints(const std::vector<Eigen::Vector2d>& pixels,
                                                           const std::vector<Eigen::Vector3d>& points,
                                                           const Eigen::Matrix3d& K,
                                                           const PixelPointRegistrationOptions& options) {
  if (!options.Check()) return Status::Error("landmark options: collinear_tolerance must be in [0, 1)");
  if (pixels.size() != points.size())
    return Status::Error("landmark pairs: " + std::to_string(pixels.size()) + " pixels but " +
                         std::to_string(points.size()) + " points");
  if (pixels.size() < 4)
    return Status::Error("2D-3D landmark registration (PnP) needs at least 4 pairs (got " +
                         std::to_string(pixels.size()) + ")");
  if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0) || K(2, 2) != 1 || K(2, 0) != 0 || K(2, 1) != 0)
    return Status::Error("K must be a finite pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  std::vector<Eigen::Vector3d> lifted;
  for (const auto& px : pixels) {
    if (!px.allFinite()) return Status::Error("landmark pixels contain NaN or infinite values");
    lifted.emplace_back(px.x(), px.y(), 0.0);
  }
  if (!AllFinite(points)) return Status::Error("landmark points contain NaN or infinite coordinates");
  if (PlanarSpread(points) <= options.collinear_tolerance)
    return Status::Error(
        "landmark points are collinear (or coincide): the pose is undetermined; add a point off that line");
  if (PlanarSpread(lifted) <= options.collinear_tolerance)
    return Status::Error("landmark pixels are collinear: the points lie in one plane through the camera centre");

  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t i = 0; i < points.size(); ++i) {
    object.emplace_back(points[i].x(), points[i].y(), points[i].z());
    image.emplace_back(pixels[i].x(), pixels[i].y());
  }
  cv::Mat camera;
  cv::eigen2cv(K, camera);
  cv::Mat rvec, tvec;
  bool ok = false;
  try {
    ok = cv::solvePnP(object, image, camera, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP);
    if (ok && options.refine)
      cv::solvePnPRefineLM(object, image, camera, cv::noArray(), rvec, tvec,
                           cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-15));
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("PnP failed: ") + e.what());
  }
  if (!ok || !cv::checkRange(rvec) || !cv::checkRange(tvec))
    return Status::Error("PnP found no pose for these landmarks");
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R;
  cv::cv2eigen(Rcv, R);
  PixelPointRegistrationResult result;
  result.cam_from_source = Rigid3(OrthonormaliseRotation(R), Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1),
                                                                             tvec.at<double>(2)));
  for (const auto& p : points)
    if (!((result.cam_from_source * p).z() > 0))
      return Status::Error("PnP pose puts landmarks behind the camera: check the pixel/point pairing and K");
  result.residuals_px = ReprojectionErrors(points, pixels, K, result.cam_from_source);
  Summarise(result.residuals_px, &result.rmsd_px, &result.max_residual_px);
  return result;
}

}  // namespace twinlabel
