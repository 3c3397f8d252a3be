#pragma once
// Pinhole camera with OpenCV distortion. OpenCV camera frame (x right, y down, z forward), pixels with the
// first pixel's centre at (0, 0) as cv::projectPoints assumes. Points in mm.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/status.h"

namespace twinlabel {

struct CameraModel {
  int width = 0;
  int height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;
  // OpenCV order k1, k2, p1, p2, k3, k4, k5, k6; num_dist says how many are used (0, 4, 5 or 8).
  std::array<double, 8> dist{};
  int num_dist = 0;

  // Builds a camera from K and an OpenCV distortion vector of length 0, 4, 5 or 8.
  static StatusOr<CameraModel> FromK(const Eigen::Matrix3d& K, int width, int height,
                                     const std::vector<double>& dist = {});
  Eigen::Matrix3d K() const;
  std::vector<double> Distortion() const;
  bool HasDistortion() const;
  // Width, height and focal lengths positive, finite values, known distortion length.
  Status Validate() const;

  // Normalised image coordinates (x/z, y/z) -> distorted normalised coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  // Inverse of Distort (iterative, converges to 1e-12 for realistic lenses). NaN where there is no pre-image
  // (beyond the radius at which an over-fitted lens model stops being monotonic, e.g. far image corners).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xy_distorted) const;

  // Projects a point in the camera frame to a pixel, with distortion. Points with z <= 0 give NaN.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_in_cam) const;
  // Projects without distortion (the pinhole image of the same K).
  Eigen::Vector2d ProjectPinhole(const Eigen::Vector3d& p_in_cam) const;
  // Ray through a (distorted) pixel, scaled to z = 1; NaN where Undistort has no answer.
  Eigen::Vector3d UnprojectRay(const Eigen::Vector2d& pixel) const;
  // The point at depth z (mm, along the optical axis) seen at a (distorted) pixel.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel, double depth) const;
  // Distorted pixel -> the pixel where the pinhole camera with the same K sees the same ray.
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& pixel) const;

  // The same camera with no distortion (the model of an undistorted image with the same K).
  CameraModel WithoutDistortion() const;
  // The camera of the image resized by (sx, sy), pixel-centre convention kept.
  CameraModel Scaled(double sx, double sy) const;
  // The camera of the crop starting at pixel (x0, y0) with the given size.
  CameraModel Cropped(int x0, int y0, int crop_width, int crop_height) const;
};

// Intrinsics standardisation of the kidney study: the 2D affine warp A = K_default * K_real^-1 that maps the
// undistorted image of K_real onto the image K_default would see (exact for a pure change of intrinsics).
Eigen::Matrix3d StandardisationWarp(const Eigen::Matrix3d& K_default, const Eigen::Matrix3d& K_real);

}  // namespace twinlabel
