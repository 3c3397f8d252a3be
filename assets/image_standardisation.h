#pragma once
// Intrinsics standardisation of training images (kidney study): undistort the frame, warp it by
// A = K_default * K_real^-1 and resize to S x S, done as ONE remap so there is a single interpolation. The same
// code serves the regression-format export and learned-pose inference.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/camera_model.h"
#include "core/status.h"

namespace twinlabel {

struct StandardisationOptions {
  // Intrinsics of the S x S output image; a pose network trained on it predicts poses for this camera.
  Eigen::Matrix3d K_default = Eigen::Matrix3d::Identity();
  int size = 224;  // output is size x size
  bool Check() const { return size > 0 && K_default(0, 0) > 0 && K_default(1, 1) > 0; }
};

// The default K_default for an S x S output: the focal length that maps the real image's shorter side onto S,
// principal point at the output centre. Deterministic for a camera, so all frames of a project agree.
Eigen::Matrix3d DefaultStandardIntrinsics(const CameraModel& reference, int size);

// Precomputed remap for one real camera: out(u, v) = frame(distort(K_real, K_default^-1 (u, v, 1))).
class FrameStandardiser {
 public:
  static StatusOr<FrameStandardiser> Create(const CameraModel& real, const StandardisationOptions& options);
  // Plain undistortion: the output is the real camera's size and K with no distortion (BOP images).
  static StatusOr<FrameStandardiser> CreateUndistorter(const CameraModel& real);
  // Standardised S x S image of a frame of the real camera (any type OpenCV remaps; size must match).
  StatusOr<cv::Mat> Apply(const cv::Mat& frame) const;
  // Where a pixel of the (distorted) real image lands in the output; the warp A applied to undistorted pixels.
  Eigen::Vector2d MapPixel(const Eigen::Vector2d& real_pixel) const;
  const CameraModel& output_camera() const { return output_camera_; }
  const CameraModel& real_camera() const { return real_; }

 private:
  static StatusOr<FrameStandardiser> Build(const CameraModel& real, const Eigen::Matrix3d& K_out, int width,
                                           int height);
  CameraModel real_;
  CameraModel output_camera_;
  Eigen::Matrix3d A_ = Eigen::Matrix3d::Identity();
  cv::Mat map_x_, map_y_;
};

}  // namespace twinlabel
