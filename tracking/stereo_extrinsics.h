#pragma once
// Stereo extrinsics (right_from_left) from one view of a planar dot-grid target seen by two calibrated cameras: the
// grid is found in each image, each camera's pose of the target solved by PnP, and the two composed. For stereo sets
// shipped with intrinsics only; one view gives a usable but not a calibration-grade estimate.
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct DotGridOptions {
  int columns = 16;          // dots per row
  int rows = 14;
  double spacing_mm = 4.0;   // centre-to-centre
  // Dark dots on a light plate; blob areas (px) accepted, wide enough for larger fiducial dots on the grid.
  double min_area_px = 50;
  double max_area_px = 6000;
  bool Check() const { return columns >= 2 && rows >= 2 && spacing_mm > 0 && min_area_px > 0 && max_area_px > min_area_px; }
};

struct DotGridView {
  std::vector<cv::Point2f> centres;  // raw (distorted) pixels, row-major, columns * rows
  Rigid3 cam_from_grid;              // grid frame: x along a row, y down the columns, z = 0 on the plate (mm)
  double rms_px = 0;                 // reprojection RMS of the PnP pose
};

// Finds the grid in an 8-bit image and solves the camera's pose of it.
StatusOr<DotGridView> FindDotGrid(const cv::Mat& image, const CameraModel& camera, const DotGridOptions& options);

struct StereoExtrinsicsEstimate {
  Rigid3 right_from_left;  // mm
  DotGridView left, right;
};

// right_from_left = right_from_grid * grid_from_left from one pair showing the whole grid.
StatusOr<StereoExtrinsicsEstimate> EstimateStereoExtrinsics(const cv::Mat& left, const cv::Mat& right,
                                                            const CameraModel& left_camera,
                                                            const CameraModel& right_camera,
                                                            const DotGridOptions& options = {});

}  // namespace twinlabel
