#pragma once
// Robust rigid pose from 2D-3D correspondences: RANSAC PnP seeded by a prior pose, then Levenberg-Marquardt
// refinement on the inliers. Pixels are in the undistorted (pinhole) image of K; points in the twin frame (mm).
#include <Eigen/Core>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct PnpOptions {
  // Inlier threshold on the reprojection error (px).
  double ransac_threshold_px = 2.0;
  // RANSAC iteration cap and confidence.
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  // Fewer inliers than this is a failure.
  int min_inliers = 12;
  // Rounds of LM refinement on the inliers, each followed by re-selecting inliers.
  int refine_rounds = 2;
  // Skip RANSAC when the prior already explains at least this fraction of correspondences (0 = always RANSAC).
  double prior_inlier_fraction_to_skip_ransac = 0.9;
  bool Check() const;
};

struct PnpResult {
  Rigid3 cam_from_twin;
  std::vector<int> inliers;            // indices into the input correspondences
  std::vector<double> errors_px;       // reprojection error of every correspondence at the final pose
  double median_reprojection_px = 0.0; // over the inliers
  bool used_ransac = false;
};

// Reprojection errors (px) of twin points under a pose in the pinhole camera K.
std::vector<double> ReprojectionErrors(const std::vector<Eigen::Vector3d>& points_in_twin,
                                       const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                       const Rigid3& cam_from_twin);

// Estimates cam_from_twin. Fails (with a reason) when there are too few correspondences or inliers.
StatusOr<PnpResult> SolvePnpPose(const std::vector<Eigen::Vector3d>& points_in_twin,
                                 const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                 const Rigid3& prior_cam_from_twin, const PnpOptions& options = {});

// Estimates cam_from_twin with no prior pose (re-acquisition after a loss): EPnP RANSAC over all the
// correspondences, then the same LM refinement as SolvePnpPose. Fails when too few correspondences agree.
// `ap3p_samples`: RANSAC on 4-point AP3P samples instead of 5-point EPnP ones (the final fit on the inliers is EPnP
// either way): cheaper per sample and fewer samples needed, different poses.
StatusOr<PnpResult> SolvePnpPoseWithoutPrior(const std::vector<Eigen::Vector3d>& points_in_twin,
                                             const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& K,
                                             const PnpOptions& options = {}, bool ap3p_samples = false);

}  // namespace twinlabel
