#include "tracking/stereo_extrinsics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

namespace twinlabel {

StatusOr<DotGridView> FindDotGrid(const cv::Mat& image, const CameraModel& camera, const DotGridOptions& options) {
  if (!options.Check()) return Status::Error("invalid dot-grid options");
  if (image.empty() || image.depth() != CV_8U) return Status::Error("the target image must be 8-bit");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error("the target image size differs from its camera's");
  cv::SimpleBlobDetector::Params p;
  p.filterByArea = true;
  p.minArea = static_cast<float>(options.min_area_px);
  p.maxArea = static_cast<float>(options.max_area_px);
  p.minCircularity = 0.5f;
  p.minInertiaRatio = 0.3f;
  p.minConvexity = 0.8f;
  p.minThreshold = 20;
  p.maxThreshold = 200;
  p.thresholdStep = 5;
  p.minDistBetweenBlobs = 8;
  DotGridView view;
  const cv::Size pattern(options.columns, options.rows);
  if (!cv::findCirclesGrid(image, pattern, view.centres, cv::CALIB_CB_SYMMETRIC_GRID,
                           cv::SimpleBlobDetector::create(p)))
    return Status::Error("no " + std::to_string(options.columns) + "x" + std::to_string(options.rows) +
                         " dot grid found in the image");
  std::vector<cv::Point3f> object;
  for (int r = 0; r < options.rows; ++r)
    for (int c = 0; c < options.columns; ++c)
      object.emplace_back(static_cast<float>(c * options.spacing_mm), static_cast<float>(r * options.spacing_mm), 0.f);
  cv::Mat K(3, 3, CV_64F), rvec, tvec;
  const Eigen::Matrix3d k = camera.K();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = k(r, c);
  const cv::Mat dist = cv::Mat(camera.Distortion()).clone();
  if (!cv::solvePnP(object, view.centres, K, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    return Status::Error("PnP failed on the dot grid");
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, K, dist, projected);
  double sum = 0;
  for (size_t i = 0; i < projected.size(); ++i) {
    const cv::Point2f e = projected[i] - view.centres[i];
    sum += e.dot(e);
  }
  view.rms_px = std::sqrt(sum / static_cast<double>(projected.size()));
  const Eigen::Vector3d w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const double angle = w.norm();
  const Eigen::Quaterniond q = angle < 1e-15 ? Eigen::Quaterniond::Identity()
                                             : Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
  view.cam_from_grid = Rigid3(q, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  return view;
}

StatusOr<StereoExtrinsicsEstimate> EstimateStereoExtrinsics(const cv::Mat& left, const cv::Mat& right,
                                                            const CameraModel& left_camera,
                                                            const CameraModel& right_camera,
                                                            const DotGridOptions& options) {
  auto l = FindDotGrid(left, left_camera, options);
  if (!l.ok()) return l.status().WithContext("left image");
  auto r = FindDotGrid(right, right_camera, options);
  if (!r.ok()) return r.status().WithContext("right image");
  // The grid finder orders both views the same way only when the first dot is the same: check with the rows.
  const cv::Point2f left_step = l->centres.back() - l->centres.front();
  const cv::Point2f right_step = r->centres.back() - r->centres.front();
  if (left_step.dot(right_step) <= 0) return Status::Error("the dot grid was found in opposite orders in the two views");
  StereoExtrinsicsEstimate estimate;
  estimate.left = *l;
  estimate.right = *r;
  estimate.right_from_left = r->cam_from_grid * l->cam_from_grid.Inverse();
  return estimate;
}

}  // namespace twinlabel
