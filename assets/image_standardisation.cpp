#include "assets/image_standardisation.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace twinlabel {

Eigen::Matrix3d DefaultStandardIntrinsics(const CameraModel& reference, int size) {
  const double scale = static_cast<double>(size) / std::min(reference.width, reference.height);
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = reference.fx * scale;
  K(1, 1) = reference.fy * scale;
  K(0, 2) = K(1, 2) = (size - 1) * 0.5;
  return K;
}

StatusOr<FrameStandardiser> FrameStandardiser::Create(const CameraModel& real, const StandardisationOptions& options) {
  if (!options.Check()) return Status::Error("standardisation needs a positive size and focal lengths");
  return Build(real, options.K_default, options.size, options.size);
}

StatusOr<FrameStandardiser> FrameStandardiser::CreateUndistorter(const CameraModel& real) {
  return Build(real, real.K(), real.width, real.height);
}

StatusOr<FrameStandardiser> FrameStandardiser::Build(const CameraModel& real, const Eigen::Matrix3d& K_out, int width,
                                                     int height) {
  if (Status s = real.Validate(); !s.ok()) return s.WithContext("real camera");
  auto out_cam = CameraModel::FromK(K_out, width, height);
  if (!out_cam.ok()) return out_cam.status().WithContext("output intrinsics");
  FrameStandardiser s;
  s.real_ = real;
  s.output_camera_ = *out_cam;
  s.A_ = StandardisationWarp(K_out, real.K());
  s.map_x_.create(height, width, CV_32FC1);
  s.map_y_.create(height, width, CV_32FC1);
  const Eigen::Matrix3d K_inv = K_out.inverse();
  for (int v = 0; v < height; ++v) {
    float* mx = s.map_x_.ptr<float>(v);
    float* my = s.map_y_.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector2d p = real.Project(K_inv * Eigen::Vector3d(u, v, 1.0));
      mx[u] = static_cast<float>(p.x());
      my[u] = static_cast<float>(p.y());
    }
  }
  return s;
}

StatusOr<cv::Mat> FrameStandardiser::Apply(const cv::Mat& frame) const {
  if (frame.cols != real_.width || frame.rows != real_.height)
    return Status::Error("frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                         " but the calibration is for " + std::to_string(real_.width) + "x" +
                         std::to_string(real_.height));
  cv::Mat out;
  cv::remap(frame, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

Eigen::Vector2d FrameStandardiser::MapPixel(const Eigen::Vector2d& real_pixel) const {
  const Eigen::Vector2d undistorted = real_.UndistortPixel(real_pixel);
  const Eigen::Vector3d h = A_ * Eigen::Vector3d(undistorted.x(), undistorted.y(), 1.0);
  return h.hnormalized();
}

}  // namespace twinlabel
