#include "tracking/stereo_cloud.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "tracking/outlier_filter.h"

namespace twinlabel {
namespace {

std::string SizeText(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

Status CheckImage(const cv::Mat& image, const CameraModel& camera, const char* which) {
  if (image.empty()) return Status::Error(std::string(which) + " image is empty");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Status::Error(std::string(which) + " image must be 8-bit grey or BGR");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error(std::string(which) + " image is " + SizeText(image.size()) + " but its calibration is for " +
                         SizeText(cv::Size(camera.width, camera.height)));
  return Status::Ok();
}

cv::Mat Grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

}  // namespace

int RefineDisparities(const cv::Mat& left_grey, const cv::Mat& right_grey, const cv::Mat& mask, int radius,
                      int iterations, cv::Mat* disparity) {
  if (radius <= 0 || iterations <= 0) return 0;
  cv::Mat L, R, Rx;
  left_grey.convertTo(L, CV_32F);
  right_grey.convertTo(R, CV_32F);
  cv::Sobel(R, Rx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  const int n = (2 * radius + 1) * (2 * radius + 1);
  std::vector<float> lw(static_cast<size_t>(n)), rw(static_cast<size_t>(n)), gw(static_cast<size_t>(n));
  int refined = 0;
  for (int y = radius; y < L.rows - radius; ++y) {
    const uint8_t* mrow = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    float* drow = disparity->ptr<float>(y);
    for (int x = radius; x < L.cols - radius; ++x) {
      if ((mrow && !mrow[x]) || !(drow[x] > 0)) continue;
      // The left window and its mean.
      double lmean = 0;
      for (int k = 0, dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx, ++k) lmean += lw[static_cast<size_t>(k)] = L.at<float>(y + dy, x + dx);
      lmean /= n;
      double d = drow[x];
      bool ok = true;
      for (int it = 0; it < iterations && ok; ++it) {
        // The right window at x - d (bilinear along the row; rows match after rectification).
        const double xr = x - d;
        const int x0 = static_cast<int>(std::floor(xr));
        const float a = static_cast<float>(xr - x0);
        if (x0 - radius < 0 || x0 + radius + 1 >= R.cols) {
          ok = false;
          break;
        }
        double rmean = 0, gmean = 0;
        for (int k = 0, dy = -radius; dy <= radius; ++dy) {
          const float* rr = R.ptr<float>(y + dy);
          const float* gr = Rx.ptr<float>(y + dy);
          for (int dx = -radius; dx <= radius; ++dx, ++k) {
            const int c = x0 + dx;
            rmean += rw[static_cast<size_t>(k)] = (1 - a) * rr[c] + a * rr[c + 1];
            gmean += gw[static_cast<size_t>(k)] = (1 - a) * gr[c] + a * gr[c + 1];
          }
        }
        rmean /= n;
        gmean /= n;
        // r = (L - Lmean) - (R(x - d) - Rmean); dr/dd = Rx(x - d) - mean(Rx).
        double jr = 0, jj = 0;
        for (int k = 0; k < n; ++k) {
          const double r = (lw[static_cast<size_t>(k)] - lmean) - (rw[static_cast<size_t>(k)] - rmean);
          const double j = gw[static_cast<size_t>(k)] - gmean;
          jr += j * r;
          jj += j * j;
        }
        if (!(jj > 1e-6)) {
          ok = false;
          break;
        }
        const double step = -jr / jj;
        d += std::clamp(step, -0.5, 0.5);
        if (std::abs(step) < 1e-3) break;
      }
      if (ok && std::abs(d - drow[x]) <= 1.0) {
        drow[x] = static_cast<float>(d);
        ++refined;
      }
    }
  }
  return refined;
}

double DisparityAtDepth(const StereoRectification& rectification, double z_mm) {
  // Q maps (x, y, d, 1) to (X, Y, Z, W) with W = Q32 d + Q33 and Z / W = f: d = (f / z - Q33) / Q32.
  const Eigen::Matrix4d& Q = rectification.Q;
  if (!(std::abs(Q(3, 2)) > 0) || !(z_mm > 0)) return 0.0;
  return (Q(2, 3) / z_mm - Q(3, 3)) / Q(3, 2);
}

int DisparityRangeForDepth(const StereoRectification& rectification, double min_depth_mm, int min_disparity) {
  const double d_max = std::max(16.0, DisparityAtDepth(rectification, min_depth_mm));
  const double range = std::max(16.0, std::ceil(std::abs(d_max)) + 1.0 - min_disparity);
  return std::min(1024, static_cast<int>(std::ceil(range / 16.0)) * 16);
}

Status LimitToDepthSpan(const Calibration& calibration, double z_near_mm, double z_far_mm, StereoCloudOptions* options) {
  if (!(z_near_mm > 0) || !(z_far_mm > z_near_mm)) return Status::Error("the depth span must be 0 < near < far");
  auto rectification = StereoRectify(calibration, options->rectify);
  if (!rectification.ok()) return rectification.status();
  options->min_depth_mm = z_near_mm;
  options->max_depth_mm = z_far_mm;
  const double d_high = DisparityAtDepth(**rectification, z_near_mm);
  const double d_low = DisparityAtDepth(**rectification, z_far_mm);
  options->match.min_disparity = std::max(0, static_cast<int>(std::floor(d_low)) - 1);
  options->match.num_disparities =
      std::max(16, static_cast<int>(std::ceil((d_high + 2 - options->match.min_disparity) / 16.0)) * 16);
  return Status::Ok();
}

StatusOr<StereoCloud> ComputeStereoCloud(const cv::Mat& left, const cv::Mat& right, const Calibration& calibration,
                                         const cv::Mat& mask_left, const StereoCloudOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.Check()) return Status::Error("invalid stereo cloud options");
  if (!calibration.IsStereo()) return Status::Error("a stereo point cloud needs a stereo calibration (R, T)");
  if (Status s = CheckImage(left, calibration.left, "left"); !s.ok()) return s;
  if (Status s = CheckImage(right, *calibration.right, "right"); !s.ok()) return s;
  if (!mask_left.empty() && (mask_left.type() != CV_8UC1 || mask_left.size() != left.size()))
    return Status::Error("the mask must be 8-bit single-channel of the left image's size (" + SizeText(left.size()) +
                         "), got " + SizeText(mask_left.size()));
  auto rectification = StereoRectify(calibration, options.rectify);
  if (!rectification.ok()) return rectification.status();
  const StereoRectification& rect = **rectification;

  StereoCloud cloud;
  cloud.baseline_mm = rect.baseline_mm;
  cv::remap(left, cloud.rectified_left, rect.left->map1, rect.left->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, cloud.rectified_right, rect.right->map1, rect.right->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::Mat rect_mask;
  if (!mask_left.empty())
    cv::remap(mask_left, rect_mask, rect.left->map1, rect.left->map2, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(0));

  const StereoMatchOptions& m = options.match;
  const int num_disparities = m.num_disparities > 0 ? (m.num_disparities + 15) / 16 * 16
                                                    : DisparityRangeForDepth(rect, options.min_depth_mm, m.min_disparity);
  cloud.num_disparities = num_disparities;
  const cv::Mat grey_left = Grey(cloud.rectified_left), grey_right = Grey(cloud.rectified_right);
  const int area = m.block_size * m.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(m.min_disparity, num_disparities, m.block_size, 8 * area, 32 * area, m.disp12_max_diff,
                             0, m.uniqueness_ratio, m.speckle_window, m.speckle_range,
                             m.full_dp ? cv::StereoSGBM::MODE_HH : cv::StereoSGBM::MODE_SGBM);
  cv::Mat disparity16;
  try {
    sgbm->compute(grey_left, grey_right, disparity16);
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("SGBM failed: ") + e.what());
  }
  disparity16.convertTo(cloud.disparity, CV_32F, 1.0 / 16.0);
  cv::Mat valid_disparity = cloud.disparity >= static_cast<float>(m.min_disparity);
  cloud.disparity.setTo(-1.f, ~valid_disparity);
  cloud.refined =
      RefineDisparities(grey_left, grey_right, rect_mask, m.refine_radius, m.refine_iterations, &cloud.disparity);

  // Reproject in the rectified left frame, then rotate into the raw left camera: p_left = R1^T p_rect.
  Eigen::Matrix3d R1;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R1(r, c) = rect.R1.at<double>(r, c);
  const Eigen::Matrix3d left_from_rect = R1.transpose();
  const Eigen::Matrix4d& Q = rect.Q;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3f> colors;
  const float invalid_below = static_cast<float>(m.min_disparity) - 0.5f;
  for (int y = 0; y < cloud.disparity.rows; ++y) {
    const float* drow = cloud.disparity.ptr<float>(y);
    const uint8_t* mrow = rect_mask.empty() ? nullptr : rect_mask.ptr<uint8_t>(y);
    for (int x = 0; x < cloud.disparity.cols; ++x) {
      if (mrow && !mrow[x]) continue;
      const float d = drow[x];
      if (!(d > invalid_below) || !(d > 0)) continue;
      ++cloud.valid_disparities;
      const Eigen::Vector4d h = Q * Eigen::Vector4d(x, y, d, 1.0);
      if (!(std::abs(h.w()) > 1e-12)) continue;
      const Eigen::Vector3d p = left_from_rect * (h.head<3>() / h.w());
      if (!(p.z() >= options.min_depth_mm && p.z() <= options.max_depth_mm)) continue;
      ++cloud.in_depth_range;
      if (y % options.stride != 0 || x % options.stride != 0) continue;
      points.push_back(p);
      if (cloud.rectified_left.channels() == 3) {
        const cv::Vec3b bgr = cloud.rectified_left.at<cv::Vec3b>(y, x);
        colors.emplace_back(bgr[2] / 255.f, bgr[1] / 255.f, bgr[0] / 255.f);
      } else {
        const float g = cloud.rectified_left.at<uint8_t>(y, x) / 255.f;
        colors.emplace_back(g, g, g);
      }
    }
  }
  const std::vector<bool> keep = DensePointFlags(points, options.outlier_radius_mm, options.outlier_min_neighbours);
  cloud.points.reserve(points.size());
  cloud.colors.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) {
      ++cloud.removed_outliers;
      continue;
    }
    cloud.points.push_back(points[i]);
    cloud.colors.push_back(colors[i]);
  }
  cloud.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return cloud;
}

}  // namespace twinlabel
