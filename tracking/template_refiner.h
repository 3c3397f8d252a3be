#pragma once
// Drift-free feature positions: a tracked feature is re-aligned with its appearance in the frame where it was
// detected, warped through the local tangent plane of the twin from that frame's pose to the current one
// (affine approximation of the plane homography and the lens), by a gain/bias-compensated Lucas-Kanade search.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "core/camera_model.h"
#include "core/rigid3.h"

namespace twinlabel {

struct TemplateRefineOptions {
  // Template half size (px): the patch is (2 * half_size + 1)^2 pixels.
  int half_size = 6;
  // Gauss-Newton iterations and the step (px) below which it stops.
  int max_iterations = 10;
  double epsilon_px = 0.01;
  // A refinement moving the point further than this from the start, or ending with a lower normalised
  // cross-correlation, is rejected.
  double max_shift_px = 2.5;
  double min_ncc = 0.8;
  bool Check() const;
};

// The appearance of one feature where it was detected: the grey reference image (raw video geometry), the
// feature's pixel there, the twin's surface normal at the point (twin frame) and the pose of that image.
struct FeatureTemplate {
  std::shared_ptr<const cv::Mat> image;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d normal_in_twin = Eigen::Vector3d::UnitZ();
  Rigid3 cam_from_twin;
  // The texture contrast of the reference image where the feature was cut, relative to the tracking pass's
  // reference (its keyframe or stored view = 1): under haze the template itself is faint.
  double contrast = 1.0;
};

// A twin point found in an image (raw pixel) with the appearance it is matched against.
struct TemplatedPoint {
  cv::Point2f pixel;
  Eigen::Vector3d p_in_twin = Eigen::Vector3d::Zero();
  std::shared_ptr<const FeatureTemplate> tmpl;
};

// Refines the raw pixel of twin point p_in_twin in `grey` (CV_8U, raw geometry) from `start`, with the template
// warped by the pose `cam_from_twin` of the current image. nullopt when the search fails the checks. `contrast`,
// when given, receives the patch's texture contrast relative to its brightness against the template's (the fitted
// gain times the template's mean over the patch's): 1 under a change of light or exposure, lower in haze or blur.
std::optional<Eigen::Vector2d> RefineAgainstTemplate(const cv::Mat& grey, const Eigen::Vector2d& start,
                                                     const FeatureTemplate& feature_template,
                                                     const Eigen::Vector3d& p_in_twin, const Rigid3& cam_from_twin,
                                                     const CameraModel& camera,
                                                     const TemplateRefineOptions& options = {},
                                                     double* contrast = nullptr);

}  // namespace twinlabel
