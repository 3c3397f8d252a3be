#pragma once
// Cached cv::remap maps for mono undistortion and stereo rectification. Maps are computed once per (camera(s),
// sizes, options) and shared; computing them for a 1920x1080 frame costs tens of ms, remapping a frame a few.
#include <memory>
#include <utility>

#include <opencv2/core.hpp>

#include "assets/calibration_io.h"
#include "core/status.h"

namespace twinlabel {

// Remap tables from an output image to the source image, with the camera model of the output image.
struct RemapMaps {
  cv::Mat map1, map2;   // CV_16SC2 + CV_16UC1 (fixed point, as cv::undistort uses)
  cv::Size size;        // output image size
  CameraModel output;   // pinhole camera of the output image (no distortion)
};

// Maps that undistort an image of `camera` into the pinhole image with the same K and size (cv::undistort's
// behaviour). Cached: the same camera returns the same shared maps.
std::shared_ptr<const RemapMaps> UndistortMaps(const CameraModel& camera);

// The undistorted image (same size, same K). Fails when the image size is not the camera's.
StatusOr<cv::Mat> UndistortImage(const cv::Mat& image, const CameraModel& camera);

struct StereoRectifyOptions {
  // OpenCV's free scaling: 0 keeps only valid pixels (zoom in), 1 keeps all source pixels, -1 OpenCV's default.
  double alpha = 0.0;
  // Principal points of both rectified images equal (cv::CALIB_ZERO_DISPARITY).
  bool zero_disparity = true;
  // Rectified image size; 0 = the cameras' size. Interlaced fields use double height here (1920x540 -> 1920x1080).
  int output_width = 0;
  int output_height = 0;
  bool Check() const { return alpha >= -1.0 && alpha <= 1.0 && output_width >= 0 && output_height >= 0; }
};

// The result of cv::stereoRectify for a calibration, with maps for both cameras.
struct StereoRectification {
  cv::Mat R1, R2;  // rectified_left_from_left, rectified_right_from_right (3x3)
  cv::Mat P1, P2;  // 3x4 projection matrices of the rectified cameras (P2 holds Tx * f)
  Eigen::Matrix4d Q = Eigen::Matrix4d::Identity();  // disparity-to-depth
  cv::Rect valid_left, valid_right;                  // rectangles of valid pixels
  std::shared_ptr<const RemapMaps> left, right;
  double baseline_mm = 0.0;  // |T|
};

// Rectification of a stereo calibration (cached per calibration and options). Fails for a mono calibration.
StatusOr<std::shared_ptr<const StereoRectification>> StereoRectify(const Calibration& calibration,
                                                                   const StereoRectifyOptions& options = {});

// Rectifies a stereo pair: each image must have its camera's size. Returns (left, right).
StatusOr<std::pair<cv::Mat, cv::Mat>> RectifyPair(const cv::Mat& left, const cv::Mat& right,
                                                  const Calibration& calibration,
                                                  const StereoRectifyOptions& options = {});

// Number of map sets computed since start (for tests and benchmarks of the cache); ClearRemapCache empties it.
int RemapMapsComputed();
void ClearRemapCache();

}  // namespace twinlabel
