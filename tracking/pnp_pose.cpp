#include "tracking/pnp_pose.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>
#include <string>

namespace twinlabel {
namespace {

void PoseToCv(const Rigid3& pose, cv::Mat& rvec, cv::Mat& tvec) {
  cv::Mat R;
  cv::eigen2cv(Eigen::Matrix3d(pose.RotationMatrix()), R);
  cv::Rodrigues(R, rvec);
  tvec = (cv::Mat_<double>(3, 1) << pose.translation.x(), pose.translation.y(), pose.translation.z());
}

Rigid3 PoseFromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d r;
  cv::cv2eigen(R, r);
  return Rigid3(OrthonormaliseRotation(r), Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

std::vector<int> Inliers(const std::vector<double>& errors, double threshold) {
  std::vector<int> out;
  for (size_t i = 0; i < errors.size(); ++i) {
    if (errors[i] < threshold) out.push_back(static_cast<int>(i));
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

}  // namespace

bool PnpOptions::Check() const {
  return ransac_threshold_px > 0 && ransac_iterations > 0 && ransac_confidence > 0 && ransac_confidence < 1 &&
         min_inliers >= 4 && refine_rounds >= 0 && prior_inlier_fraction_to_skip_ransac >= 0 &&
         prior_inlier_fraction_to_skip_ransac <= 1;
}

std::vector<double> ReprojectionErrors(const std::vector<Eigen::Vector3d>& points_in_twin,
                                       const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                       const Rigid3& cam_from_twin) {
  std::vector<double> errors(points_in_twin.size());
  const Eigen::Matrix3d R = cam_from_twin.RotationMatrix();
  for (size_t i = 0; i < points_in_twin.size(); ++i) {
    const Eigen::Vector3d p = R * points_in_twin[i] + cam_from_twin.translation;
    if (!(p.z() > 1e-9)) {
      errors[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    const Eigen::Vector2d px(K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2));
    errors[i] = (px - pixels[i]).norm();
  }
  return errors;
}

namespace {

double ReprojectionCost(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                        const std::vector<int>& use, const Eigen::Matrix3d& K, const Rigid3& pose) {
  double cost = 0.0;
  for (int i : use) {
    const Eigen::Vector3d p = pose * points[static_cast<size_t>(i)];
    if (!(p.z() > 1e-9)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d r(K(0, 0) * p.x() / p.z() + K(0, 2) - pixels[static_cast<size_t>(i)].x(),
                            K(1, 1) * p.y() / p.z() + K(1, 2) - pixels[static_cast<size_t>(i)].y());
    cost += r.squaredNorm();
  }
  return cost;
}

// Levenberg-Marquardt on the squared reprojection error of the `use` correspondences, with the analytic
// Jacobian of the pinhole projection and a left-multiplied pose increment. Replaces cv::solvePnPRefineLM, which
// spent most of its time in generic projectPoints calls (4 refinements per tracked frame).
Rigid3 RefineReprojection(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                          const std::vector<int>& use, const Eigen::Matrix3d& K, Rigid3 pose) {
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  double cost = ReprojectionCost(points, pixels, use, K, pose);
  if (!std::isfinite(cost)) return pose;
  double lambda = 1e-3;
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : use) {
      const Eigen::Vector3d p = pose * points[static_cast<size_t>(i)];
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r(fx * p.x() * iz + cx - pixels[static_cast<size_t>(i)].x(),
                              fy * p.y() * iz + cy - pixels[static_cast<size_t>(i)].y());
      Eigen::Matrix<double, 2, 3> dproj;
      dproj << fx * iz, 0, -fx * p.x() * iz * iz, 0, fy * iz, -fy * p.y() * iz * iz;
      Eigen::Matrix<double, 3, 6> dp;
      dp.leftCols<3>().setIdentity();
      dp.rightCols<3>() << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;  // -[p]x
      const Eigen::Matrix<double, 2, 6> J = dproj * dp;
      H.noalias() += J.transpose() * J;
      g.noalias() += J.transpose() * r;
    }
    bool accepted = false;
    while (lambda < 1e8) {
      Eigen::Matrix<double, 6, 6> damped = H;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 6, 1> delta = -damped.ldlt().solve(g);
      if (!delta.allFinite()) break;
      const Eigen::Vector3d omega = delta.tail<3>();
      const double angle = omega.norm();
      const Eigen::Quaterniond dq =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega / angle)) : Eigen::Quaterniond::Identity();
      Rigid3 candidate;
      candidate.rotation = (dq * pose.rotation).normalized();
      candidate.translation = dq * pose.translation + delta.head<3>();
      const double candidate_cost = ReprojectionCost(points, pixels, use, K, candidate);
      if (candidate_cost < cost) {
        const bool tiny = angle < 1e-10 && delta.head<3>().norm() < 1e-8;
        pose = candidate;
        cost = candidate_cost;
        lambda = std::max(1e-7, lambda * 0.1);
        accepted = !tiny;
        break;
      }
      lambda *= 10.0;
    }
    if (!accepted) break;
  }
  return pose;
}

}  // namespace

StatusOr<PnpResult> SolvePnpPose(const std::vector<Eigen::Vector3d>& points_in_twin,
                                 const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                 const Rigid3& prior_cam_from_twin, const PnpOptions& options) {
  if (!options.Check()) throw std::invalid_argument("SolvePnpPose: invalid PnpOptions");
  if (points_in_twin.size() != pixels.size()) throw std::invalid_argument("SolvePnpPose: size mismatch");
  const int n = static_cast<int>(points_in_twin.size());
  if (n < options.min_inliers) {
    return Status::Error("too few correspondences for a pose (" + std::to_string(n) + " < " +
                         std::to_string(options.min_inliers) + ")");
  }
  std::vector<cv::Point3f> object(static_cast<size_t>(n));
  std::vector<cv::Point2f> image(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    object[static_cast<size_t>(i)] = cv::Point3f(static_cast<float>(points_in_twin[i].x()),
                                                 static_cast<float>(points_in_twin[i].y()),
                                                 static_cast<float>(points_in_twin[i].z()));
    image[static_cast<size_t>(i)] = cv::Point2f(static_cast<float>(pixels[i].x()), static_cast<float>(pixels[i].y()));
  }
  cv::Mat camera_matrix;
  cv::eigen2cv(K, camera_matrix);
  PnpResult result;
  Rigid3 pose = prior_cam_from_twin;
  std::vector<int> inliers = Inliers(ReprojectionErrors(points_in_twin, pixels, K, pose), options.ransac_threshold_px);
  if (options.prior_inlier_fraction_to_skip_ransac <= 0 ||
      static_cast<double>(inliers.size()) < options.prior_inlier_fraction_to_skip_ransac * n) {
    cv::Mat rvec, tvec;
    PoseToCv(prior_cam_from_twin, rvec, tvec);
    std::vector<int> ransac_inliers;
    const bool ok = cv::solvePnPRansac(object, image, camera_matrix, cv::noArray(), rvec, tvec, true,
                                       options.ransac_iterations, static_cast<float>(options.ransac_threshold_px),
                                       options.ransac_confidence, ransac_inliers, cv::SOLVEPNP_ITERATIVE);
    result.used_ransac = true;
    if (ok && cv::checkRange(rvec) && cv::checkRange(tvec)) {
      const Rigid3 candidate = PoseFromCv(rvec, tvec);
      std::vector<int> candidate_inliers =
          Inliers(ReprojectionErrors(points_in_twin, pixels, K, candidate), options.ransac_threshold_px);
      if (candidate_inliers.size() > inliers.size()) {
        pose = candidate;
        inliers = std::move(candidate_inliers);
      }
    }
  }
  if (static_cast<int>(inliers.size()) < options.min_inliers) {
    return Status::Error("too few inliers for a pose (" + std::to_string(inliers.size()) + " of " +
                         std::to_string(n) + ")");
  }
  for (int round = 0; round < options.refine_rounds; ++round) {
    const Rigid3 refined = RefineReprojection(points_in_twin, pixels, inliers, K, pose);
    if (!refined.IsValid()) break;
    std::vector<int> refined_inliers =
        Inliers(ReprojectionErrors(points_in_twin, pixels, K, refined), options.ransac_threshold_px);
    if (static_cast<int>(refined_inliers.size()) < options.min_inliers) break;
    pose = refined;
    const bool same = refined_inliers == inliers;
    inliers = std::move(refined_inliers);
    if (same) break;
  }
  result.cam_from_twin = pose;
  result.errors_px = ReprojectionErrors(points_in_twin, pixels, K, pose);
  result.inliers = Inliers(result.errors_px, options.ransac_threshold_px);
  if (static_cast<int>(result.inliers.size()) < options.min_inliers) {
    return Status::Error("too few inliers after refinement (" + std::to_string(result.inliers.size()) + ")");
  }
  std::vector<double> inlier_errors;
  for (int i : result.inliers) inlier_errors.push_back(result.errors_px[static_cast<size_t>(i)]);
  result.median_reprojection_px = Median(inlier_errors);
  return result;
}

}  // namespace twinlabel

namespace twinlabel {

StatusOr<PnpResult> SolvePnpPoseWithoutPrior(const std::vector<Eigen::Vector3d>& points_in_twin,
                                             const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                             const PnpOptions& options, bool ap3p_samples) {
  if (!options.Check()) throw std::invalid_argument("SolvePnpPoseWithoutPrior: invalid PnpOptions");
  if (points_in_twin.size() != pixels.size()) throw std::invalid_argument("SolvePnpPoseWithoutPrior: size mismatch");
  const int n = static_cast<int>(points_in_twin.size());
  if (n < std::max(options.min_inliers, 6)) {
    return Status::Error("too few correspondences for a pose (" + std::to_string(n) + ")");
  }
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  for (int i = 0; i < n; ++i) {
    object.emplace_back(static_cast<float>(points_in_twin[i].x()), static_cast<float>(points_in_twin[i].y()),
                        static_cast<float>(points_in_twin[i].z()));
    image.emplace_back(static_cast<float>(pixels[i].x()), static_cast<float>(pixels[i].y()));
  }
  cv::Mat camera_matrix;
  cv::eigen2cv(K, camera_matrix);
  cv::Mat rvec, tvec;
  std::vector<int> ransac_inliers;
  const bool ok = cv::solvePnPRansac(object, image, camera_matrix, cv::noArray(), rvec, tvec, false,
                                     options.ransac_iterations, static_cast<float>(options.ransac_threshold_px),
                                     options.ransac_confidence, ransac_inliers,
                                     ap3p_samples ? cv::SOLVEPNP_AP3P : cv::SOLVEPNP_EPNP);
  if (!ok || !cv::checkRange(rvec) || !cv::checkRange(tvec) ||
      static_cast<int>(ransac_inliers.size()) < options.min_inliers) {
    return Status::Error("no pose explains " + std::to_string(options.min_inliers) + " of the " + std::to_string(n) +
                         " matches");
  }
  const Rigid3 start = PoseFromCv(rvec, tvec);
  if (!start.IsValid() || start.translation.z() <= 0) return Status::Error("the pose found is behind the camera");
  PnpOptions refine = options;
  refine.prior_inlier_fraction_to_skip_ransac = 1e-9;  // the RANSAC pose is the prior: refine it, do not restart
  return SolvePnpPose(points_in_twin, pixels, K, start, refine);
}

}  // namespace twinlabel
