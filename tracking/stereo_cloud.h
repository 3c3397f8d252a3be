#pragma once
// Dense point clouds from a calibrated stereo pair: rectification (maps cached by assets/undistort_maps), OpenCV
// semi-global block matching on the rectified pair, reprojection with Q, rotation back into the raw LEFT camera
// frame (mm), restricted to a mask in the raw left image, and removal of isolated points.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "assets/calibration_io.h"
#include "assets/undistort_maps.h"
#include "core/status.h"

namespace twinlabel {

struct StereoMatchOptions {
  // Disparity search range in rectified pixels: [min_disparity, min_disparity + num_disparities). num_disparities
  // is rounded up to a multiple of 16; 0 = chosen from min_depth_mm (the largest disparity that depth can give).
  int min_disparity = 0;
  int num_disparities = 0;
  int block_size = 5;          // odd, 1..31
  int uniqueness_ratio = 10;   // percent; SGBM's margin of the best over the second-best cost
  int speckle_window = 100;    // px; 0 = no speckle filtering
  int speckle_range = 2;       // disparity levels (of 1 px) inside one speckle
  int disp12_max_diff = 1;     // left-right consistency (px); < 0 = off
  bool full_dp = false;        // 8-path SGBM (MODE_HH) instead of 5 paths
  // Sub-pixel refinement of each SGBM disparity by Gauss-Newton on zero-mean window differences (1D Lucas-Kanade
  // along the row), which removes most of SGBM's pixel-locking bias; 0 = off. Window of 2 * radius + 1 px.
  int refine_radius = 3;
  int refine_iterations = 4;
  bool Check() const {
    return min_disparity >= 0 && num_disparities >= 0 && num_disparities <= 1024 && block_size >= 1 &&
           block_size <= 31 && block_size % 2 == 1 && uniqueness_ratio >= 0 && uniqueness_ratio <= 100 &&
           speckle_window >= 0 && speckle_range >= 0 &&
           refine_radius >= 0 && refine_radius <= 15 && refine_iterations >= 0;
  }
};

struct StereoCloudOptions {
  StereoRectifyOptions rectify;
  StereoMatchOptions match;
  // Points outside [min_depth_mm, max_depth_mm] (z in the left camera frame) are dropped.
  double min_depth_mm = 20.0;
  double max_depth_mm = 500.0;
  // Keep every stride-th rectified pixel in x and y (1 = all).
  int stride = 1;
  // Isolated points: dropped when fewer than outlier_min_neighbours others lie within outlier_radius_mm
  // (tracking/outlier_filter.h); outlier_min_neighbours <= 0 turns this off.
  double outlier_radius_mm = 2.0;
  int outlier_min_neighbours = 4;
  bool Check() const {
    return rectify.Check() && match.Check() && min_depth_mm > 0 && max_depth_mm > min_depth_mm && stride >= 1 &&
           outlier_radius_mm > 0;
  }
};

struct StereoCloud {
  std::vector<Eigen::Vector3d> points;  // raw left camera frame (OpenCV axes), mm
  std::vector<Eigen::Vector3f> colors;  // RGB 0..1 from the rectified left image, one per point
  cv::Mat disparity;                    // CV_32F rectified-left disparity (px), <= 0 where invalid
  cv::Mat rectified_left, rectified_right;
  int valid_disparities = 0;            // valid disparities inside the (rectified) mask
  int in_depth_range = 0;               // of those, within [min_depth_mm, max_depth_mm] (before stride)
  int removed_outliers = 0;
  int refined = 0;                      // disparities moved by the sub-pixel refinement
  int num_disparities = 0;              // the search range used
  double baseline_mm = 0;
  double time_ms = 0;
};

// The cloud of a stereo pair. left/right are 8-bit grey or BGR images of the calibration's left/right camera size
// (for row-interlaced video: the fields of assets/stereo_frames.h with rectify.output_height = 2 * field height).
// mask_left: CV_8U in the raw left image geometry, non-zero where points are wanted; empty = everywhere.
// Fails for a mono calibration, wrong image sizes or types, a mask of another size, or invalid options.
StatusOr<StereoCloud> ComputeStereoCloud(const cv::Mat& left, const cv::Mat& right, const Calibration& calibration,
                                         const cv::Mat& mask_left, const StereoCloudOptions& options = {});

// Refines disparities (CV_32F, in place) of rectified grey images by 1D Lucas-Kanade; returns how many were
// refined. Pixels where mask (rectified geometry, may be empty) is zero, or whose disparity is <= 0, are left alone;
// a refinement that moves by more than one pixel or leaves the image is discarded.
int RefineDisparities(const cv::Mat& left_grey, const cv::Mat& right_grey, const cv::Mat& mask, int radius,
                      int iterations, cv::Mat* disparity);

// The rectified disparity (px) of a point at depth z_mm (rectified left frame), from Q.
double DisparityAtDepth(const StereoRectification& rectification, double z_mm);

// Restricts options to depths [z_near_mm, z_far_mm]: sets min/max_depth_mm and the disparity search range for
// them (fewer lost columns, and no second match on a repetitive pattern such as a calibration grid).
Status LimitToDepthSpan(const Calibration& calibration, double z_near_mm, double z_far_mm, StereoCloudOptions* options);

// The disparity-search range (a multiple of 16, at least 16) for points no nearer than min_depth_mm.
int DisparityRangeForDepth(const StereoRectification& rectification, double min_depth_mm, int min_disparity);

}  // namespace twinlabel
