#include "assets/calibration_io.h"

#include <filesystem>

#include <opencv2/core.hpp>
#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>

#include "assets/calibration_formats.h"

namespace twinlabel {
namespace {

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

// No distortion is written as five zeros: OpenCV cannot read back an empty 1x0 matrix.
cv::Mat DistortionRow(const CameraModel& cam) {
  cv::Mat d = cv::Mat::zeros(1, cam.num_dist == 0 ? 5 : cam.num_dist, CV_64F);
  for (int i = 0; i < cam.num_dist; ++i) d.at<double>(0, i) = cam.dist[i];
  return d;
}

}  // namespace

StatusOr<Calibration> LoadCalibration(const std::string& path, int width_hint, int height_hint) {
  CalibrationReadOptions options;
  options.width_hint = width_hint;
  options.height_hint = height_hint;
  return ReadCalibration(path, options);
}

Status SaveCalibration(const std::string& path, const Calibration& calibration) {
  if (Status s = calibration.left.Validate(); !s.ok()) return s.WithContext("left camera");
  if (calibration.right.has_value() != calibration.right_from_left.has_value())
    return Status::Error("a stereo calibration needs both the right camera and right_from_left");
  if (calibration.right) {
    if (Status s = calibration.right->Validate(); !s.ok()) return s.WithContext("right camera");
  }
  try {
    cv::FileStorage out(path, cv::FileStorage::WRITE);
    if (!out.isOpened()) return Status::Error("cannot write " + path);
    out << "image_width" << calibration.left.width;
    out << "image_height" << calibration.left.height;
    out << "camera_matrix" << ToCv(calibration.left.K());
    out << "distortion_coefficients" << DistortionRow(calibration.left);
    if (calibration.right) {
      if (calibration.right->width != calibration.left.width || calibration.right->height != calibration.left.height) {
        out << "right_image_width" << calibration.right->width;
        out << "right_image_height" << calibration.right->height;
      }
      out << "right_camera_matrix" << ToCv(calibration.right->K());
      out << "right_distortion_coefficients" << DistortionRow(*calibration.right);
      out << "R" << ToCv(calibration.right_from_left->RotationMatrix());
      out << "T" << ToCv(calibration.right_from_left->translation);
      out << "units" << "mm";
    }
    if (calibration.Q) out << "Q" << ToCv(*calibration.Q);
    out.release();
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write " + path + " (" + e.err + ")");
  }
  return Status::Ok();
}

}  // namespace twinlabel
