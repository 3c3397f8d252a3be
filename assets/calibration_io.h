#pragma once
// Camera calibration files: OpenCV FileStorage YAML/XML (our keys and stereo_calib M1/D1/M2/D2/R/T),
// scikit-surgery text files, ROS camera_info YAML, the 4x4 reprojection matrix Q.
#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct Calibration {
  CameraModel left;                         // the (only) camera for mono
  std::optional<CameraModel> right;         // stereo
  std::optional<Rigid3> right_from_left;    // stereo extrinsics, translation in mm
  std::optional<Eigen::Matrix4d> Q;         // disparity-to-depth matrix, when given
  bool IsStereo() const { return right.has_value() && right_from_left.has_value(); }
};

// Reads a calibration. Formats without an image size take it from width_hint/height_hint (0 = unknown: error).
StatusOr<Calibration> LoadCalibration(const std::string& path, int width_hint = 0, int height_hint = 0);
// Writes our OpenCV FileStorage YAML (camera_matrix, distortion_coefficients, image_width, image_height, and for
// stereo right_camera_matrix, right_distortion_coefficients, R, T).
Status SaveCalibration(const std::string& path, const Calibration& calibration);

}  // namespace twinlabel
