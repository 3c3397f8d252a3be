#pragma once
// Readers behind LoadCalibration: format detection by content, OpenCV FileStorage (our keys, stereo_calib
// M1/D1/M2/D2/R/T and intrinsics.yml + extrinsics.yml pairs), ROS camera_info YAML, scikit-surgery text/XML sets,
// and a 4x4 reprojection matrix Q. Stereo extrinsics are always returned as right_from_left (mm).
#include <string>

#include <Eigen/Core>

#include "assets/calibration_io.h"
#include "core/status.h"

namespace twinlabel {

enum class CalibrationFormat {
  kOpenCvFileStorage,  // our keys (camera_matrix, ...) or OpenCV's calibration sample output
  kOpenCvStereoCalib,  // M1 D1 M2 D2 (+ R T from the same file or a sibling extrinsics.yml)
  kRosCameraInfo,      // camera_info YAML: camera_matrix.data, distortion_model, distortion_coefficients.data
  kScikitSurgery,      // calib.left.intrinsic(s).txt/.xml, calib.*.distortion, calib.l2r.4x4, calib.r2l.* ...
  kReprojectionQ,      // a 4x4 disparity-to-depth matrix alone: a rectified stereo pair
  kOpenCas,            // Open-CAS *_Calibration.txt: "RAT", 2 cameras, size, K, 8 distortion terms, R, T
  kUnknown,
};

// "opencv", "opencv-stereo-calib", "ros-camera-info", "scikit-surgery", "q-matrix", "opencas" or "unknown".
const char* CalibrationFormatName(CalibrationFormat format);

// Largest image width or height a calibration may state (16K video is 15360 wide).
inline constexpr int kMaxCalibrationImageSide = 32768;

struct CalibrationReadOptions {
  // Image size for formats that do not store one (scikit-surgery, stereo_calib, Q); 0 = unknown.
  int width_hint = 0;
  int height_hint = 0;
  // When the size is unknown and no hint is given: true returns cameras with width = height = 0 (for describing
  // a file), false fails with a message asking for the size.
  bool allow_unknown_size = false;
  bool Check() const { return width_hint >= 0 && height_hint >= 0; }
};

// What a calibration file is, judged from its content (and, for scikit-surgery sets, its name). A directory is
// judged by the calibration files inside it.
StatusOr<CalibrationFormat> DetectCalibrationFormat(const std::string& path);

// Reads any supported calibration file or directory. LoadCalibration is this with allow_unknown_size = false.
StatusOr<Calibration> ReadCalibration(const std::string& path, const CalibrationReadOptions& options);

// A rectified stereo calibration from Q = [1 0 0 -cx; 0 1 0 -cy; 0 0 0 f; 0 0 -1/Tx (cx - cx')/Tx] (OpenCV's
// stereoRectify): two distortion-free cameras with focal f, right_from_left = translation (Tx, 0, 0), Q kept.
StatusOr<Calibration> CalibrationFromQ(const Eigen::Matrix4d& Q, int width, int height);

// Reads a whitespace-separated numeric matrix (scikit-surgery .txt/.4x4), or the first matrix node of an OpenCV
// FileStorage file. Rows and columns as stored.
StatusOr<Eigen::MatrixXd> ReadMatrixFile(const std::string& path);

namespace calibration_internal {

// Shared by the readers: a camera from K, distortion and a size that may be unknown (0) when allowed.
StatusOr<CameraModel> MakeCamera(const Eigen::Matrix3d& K, const std::vector<double>& dist, int width, int height,
                                 const CalibrationReadOptions& options, const std::string& what);
// Distortion vectors of 12 or 14 OpenCV coefficients are accepted when the extra terms are zero.
StatusOr<std::vector<double>> NormaliseDistortion(const std::vector<double>& dist, const std::string& what);
// A rigid transform from R (3x3 or a 3-vector rotation vector) and T (3 values), with checks.
StatusOr<Rigid3> MakeRigid(const Eigen::MatrixXd& R, const Eigen::MatrixXd& T, const std::string& what);

StatusOr<Calibration> ReadFileStorageCalibration(const std::string& path, const CalibrationReadOptions& options);
// Which FileStorage dialect a file is (our keys, stereo_calib or ROS), or kUnknown when no calibration key is found.
CalibrationFormat ClassifyFileStorage(const std::string& path);
// The first node of a FileStorage file that reads as a matrix (scikit-surgery's one-matrix XML files).
StatusOr<Eigen::MatrixXd> ReadFirstFileStorageMatrix(const std::string& path);
// True when the text starts like an OpenCV FileStorage or YAML document rather than bare numbers.
bool LooksLikeFileStorage(const std::string& head);
StatusOr<Calibration> CalibrationFromQWithOptions(const Eigen::Matrix4d& Q, const CalibrationReadOptions& options);
StatusOr<Calibration> ReadScikitSurgeryCalibration(const std::string& directory,
                                                   const CalibrationReadOptions& options);
// True when the directory holds a scikit-surgery left/mono intrinsics file.
bool HasScikitSurgeryFiles(const std::string& directory);
// True when a file's first bytes are an Open-CAS calibration ("RAT" and a camera count).
bool LooksLikeOpenCasCalibration(const std::string& head);
StatusOr<Calibration> ReadOpenCasCalibration(const std::string& path, const CalibrationReadOptions& options);
// True for file names of the scikit-surgery set (calib.left.intrinsic.txt, calib.l2r.4x4, ...).
bool IsScikitSurgeryFileName(const std::string& filename);

}  // namespace calibration_internal
}  // namespace twinlabel
