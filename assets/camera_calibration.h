#pragma once
// Mono and stereo camera calibration from board views (OpenCV calibrateCamera / stereoCalibrate / stereoRectify)
// with robust view selection: calibrate, drop views whose RMS is an outlier, calibrate again. Pixels follow
// OpenCV; board and translations in mm; right_from_left maps left-camera points to the right camera frame.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "assets/board_detection.h"
#include "assets/calibration_io.h"
#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct CameraCalibrationOptions {
  // Distortion coefficients solved: 4 (k1 k2 p1 p2), 5 (+ k3) or 8 (rational model).
  int num_dist = 5;
  // Solve one focal length (fx = fy), as OpenCV's calibration sample with -a 1.
  bool fix_aspect_ratio = false;
  // Fix p1 = p2 = 0.
  bool zero_tangent = false;
  // A view is an outlier when its RMS exceeds median + mad_factor * 1.4826 * MAD of the views' RMS ...
  double mad_factor = 3.0;
  // ... and also exceeds ratio_floor * median and abs_floor_px (so that consistent sub-pixel views are not
  // dropped for being a few hundredths above a tiny spread).
  double ratio_floor = 2.0;
  double abs_floor_px = 0.5;
  // Fewer usable views than this is an error; dropping outliers never goes below it.
  int min_views = 3;
  bool Check() const;
};

// One view (or stereo pair) in the solve: its RMS reprojection error (px) and whether it was kept.
struct ViewQuality {
  std::string name;
  double rms_px = 0;        // in the first solve (all views); for kept views, in the final solve
  bool kept = true;
  std::string reason;       // why it was dropped; empty when kept
  int points = 0;
};

struct MonoCalibrationResult {
  CameraModel camera;
  double rms_px = 0;                  // overall RMS of the final solve over the kept views
  double first_rms_px = 0;            // overall RMS of the first solve over all views
  double outlier_threshold_px = 0;    // views above this were dropped
  int views_found = 0;                // views given
  int views_used = 0;                 // views in the final solve
  std::vector<ViewQuality> views;     // one per given view, in order
  std::vector<cv::Vec3d> rvecs, tvecs;  // board poses (cam_from_board) of the kept views, in order
};

// Calibrates one camera from its views (at least options.min_views, each with >= 6 points) of the board.
StatusOr<MonoCalibrationResult> CalibrateMono(const std::vector<BoardView>& views, const BoardSpec& spec,
                                              cv::Size image_size, const CameraCalibrationOptions& options);

struct StereoCalibrationResult {
  MonoCalibrationResult left, right;  // each camera from all of its own views
  Rigid3 right_from_left;             // mm
  double rms_px = 0;                  // stereoCalibrate RMS over the kept pairs (both cameras)
  double outlier_threshold_px = 0;
  int pairs_found = 0;
  int pairs_used = 0;
  std::vector<ViewQuality> pairs;     // one per given pair
  double baseline_mm = 0;
  cv::Mat R1, R2, P1, P2, Q;          // stereoRectify (CALIB_ZERO_DISPARITY, alpha -1)
  Calibration ToCalibration() const;
};

// Calibrates a stereo rig: each camera alone from its own views, then the extrinsics from the pairs (the same board
// pose seen by both) with the intrinsics fixed, then the rectification.
StatusOr<StereoCalibrationResult> CalibrateStereo(const std::vector<BoardView>& left_views,
                                                  const std::vector<BoardView>& right_views,
                                                  const std::vector<std::pair<BoardView, BoardView>>& pairs,
                                                  const BoardSpec& spec, cv::Size image_size,
                                                  const CameraCalibrationOptions& options);

// Writes the calibration YAML our readers read (calibration_io.h keys) plus the rectification (R1 R2 P1 P2 Q),
// the RMS figures and the board, atomically: a temporary file next to `path`, renamed over it when complete.
Status WriteMonoCalibration(const std::string& path, const MonoCalibrationResult& result, const BoardSpec& spec);
Status WriteStereoCalibration(const std::string& path, const StereoCalibrationResult& result, const BoardSpec& spec);

// An image of `image_size` showing where the corners of each view fell: kept views in colour with the board's
// outline, dropped views in red. `views` and `quality` are parallel.
cv::Mat DrawCoverage(cv::Size image_size, const std::vector<BoardView>& views, const std::vector<ViewQuality>& quality);

// Writes an image atomically (temporary file + rename); the format follows the extension of `path`.
Status WriteImageAtomic(const std::string& path, const cv::Mat& image);

}  // namespace twinlabel
