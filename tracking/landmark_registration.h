#pragma once
// Registration from paired landmarks: 3D-3D pairs by Kabsch/Umeyama (rigid, or similarity when asked) and 2D-3D
// pairs (pixel, model point) by PnP. Every pair is trusted (no outlier rejection): these are points a person placed.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

// Least-squares transform with target_i ~ scale * R * source_i + t over the pairs (Kabsch; Umeyama's scale when
// estimate_scale). No input checks: the caller guarantees >= 3 finite, non-collinear pairs of equal count.
// The scale (1 without estimate_scale) is written to *scale when given.
Rigid3 FitPointPairs(std::span<const Eigen::Vector3d> source, std::span<const Eigen::Vector3d> target,
                     bool estimate_scale = false, double* scale = nullptr);

// Ratio of the second to the first singular value of the centred points: 0 for collinear (or coincident) points,
// about 1 for points spread in at least two directions. Shape-only, independent of units.
double PlanarSpread(std::span<const Eigen::Vector3d> points);

struct PointPairRegistrationOptions {
  // Also estimate a uniform scale (Umeyama similarity). Off: a rigid transform, as poses are in mm.
  bool estimate_scale = false;
  // Point sets whose PlanarSpread is below this are rejected as collinear.
  double collinear_tolerance = 1e-4;
  bool Check() const { return collinear_tolerance >= 0 && collinear_tolerance < 1; }
};

struct PointPairRegistrationResult {
  // p_in_target = scale * (target_from_source.rotation * p_in_source) + target_from_source.translation.
  Rigid3 target_from_source;
  double scale = 1.0;
  std::vector<double> residuals_mm;  // |mapped source_i - target_i| per pair, in the target frame
  double fre_mm = 0;                 // fiducial registration error: RMS of the residuals
  double max_residual_mm = 0;
};

// Registers 3D landmark pairs (mm). Fails with a message for fewer than 3 pairs, unequal counts, non-finite
// coordinates or collinear points.
StatusOr<PointPairRegistrationResult> RegisterPointPairs(const std::vector<Eigen::Vector3d>& source,
                                                         const std::vector<Eigen::Vector3d>& target,
                                                         const PointPairRegistrationOptions& options = {});

struct PixelPointRegistrationOptions {
  // Point sets (model points, or the pixels' bearing rays) whose PlanarSpread is below this are degenerate.
  double collinear_tolerance = 1e-4;
  // Levenberg-Marquardt polishing of the SQPnP solution on all pairs.
  bool refine = true;
  bool Check() const { return collinear_tolerance >= 0 && collinear_tolerance < 1; }
};

struct PixelPointRegistrationResult {
  Rigid3 cam_from_source;            // OpenCV camera frame; p_in_cam = cam_from_source * point
  std::vector<double> residuals_px;  // reprojection error per pair
  double rmsd_px = 0;                // RMS of the reprojection errors
  double max_residual_px = 0;
};

// Camera pose from pixel/model-point pairs in the undistorted image of the pinhole K (pixel centres at integers,
// as OpenCV). Fails with a message for fewer than 4 pairs, unequal counts, non-finite values, an invalid K,
// collinear points or rays, or a solution with points behind the camera.
StatusOr<PixelPointRegistrationResult> RegisterPixelPoints(const std::vector<Eigen::Vector2d>& pixels,
                                                           const std::vector<Eigen::Vector3d>& points,
                                                           const Eigen::Matrix3d& K,
                                                           const PixelPointRegistrationOptions& options = {});

}  // namespace twinlabel
