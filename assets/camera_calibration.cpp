#include "assets/camera_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace twinlabel {
namespace {

using ObjectPoints = std::vector<std::vector<cv::Point3f>>;
using ImagePoints = std::vector<std::vector<cv::Point2f>>;

// The smallest number of corners a view needs to constrain its own board pose and the intrinsics.
constexpr int kMinPointsPerView = 6;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int CalibrationFlags(const CameraCalibrationOptions& options) {
  int flags = 0;
  if (options.num_dist == 4) flags |= cv::CALIB_FIX_K3;
  if (options.num_dist == 8) flags |= cv::CALIB_RATIONAL_MODEL;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  return flags;
}

// Marks outliers among `rms` (views with `eligible` set): returns the threshold and sets dropped[i] with a reason.
// The worst views go first, and never so many that fewer than min_views remain.
double MarkOutliers(const std::vector<double>& rms, const CameraCalibrationOptions& options,
                    std::vector<ViewQuality>* quality) {
  const double median = Median(rms);
  std::vector<double> deviation;
  for (double r : rms) deviation.push_back(std::abs(r - median));
  const double mad = Median(deviation);
  const double statistical = median + options.mad_factor * 1.4826 * mad;
  const double threshold = std::max({statistical, options.ratio_floor * median, options.abs_floor_px});
  std::vector<size_t> order(rms.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return rms[a] > rms[b]; });
  int remaining = static_cast<int>(rms.size());
  for (size_t i : order) {
    if (rms[i] <= threshold) break;
    if (remaining - 1 < options.min_views) {
      (*quality)[i].reason.clear();
      break;
    }
    (*quality)[i].kept = false;
    (*quality)[i].reason = cv::format(
        "RMS outlier: %.3f px > %.3f px (the largest of median %.3f + %.1f x 1.4826 x MAD %.3f, %.1f x median, "
        "%.2f px)",
        rms[i], threshold, median, options.mad_factor, mad, options.ratio_floor, options.abs_floor_px);
    --remaining;
  }
  return threshold;
}

struct MonoSolve {
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<double> per_view;
  double rms = 0;
};

MonoSolve SolveMono(const ObjectPoints& object, const ImagePoints& image, cv::Size size,
                    const CameraCalibrationOptions& options) {
  MonoSolve s;
  s.K = cv::Mat::eye(3, 3, CV_64F);
  s.dist = cv::Mat::zeros(options.num_dist == 8 ? 8 : 5, 1, CV_64F);
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  s.rms = cv::calibrateCamera(object, image, size, s.K, s.dist, s.rvecs, s.tvecs, std_intrinsics, std_extrinsics,
                              per_view, CalibrationFlags(options),
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
  per_view.convertTo(per_view, CV_64F);
  for (int i = 0; i < per_view.rows * per_view.cols; ++i) s.per_view.push_back(per_view.at<double>(i));
  return s;
}

StatusOr<CameraModel> ToCamera(const cv::Mat& K, const cv::Mat& dist, cv::Size size, int num_dist) {
  Eigen::Matrix3d k;
  cv::cv2eigen(K, k);
  std::vector<double> d;
  for (int i = 0; i < num_dist; ++i) d.push_back(dist.at<double>(i));
  for (double v : d)
    if (!std::isfinite(v)) return Status::Error("the solve gave non-finite distortion; the views do not constrain it");
  return CameraModel::FromK(k, size.width, size.height, d);
}

cv::Mat KOf(const CameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

cv::Mat DistOf(const CameraModel& c, int length) {
  cv::Mat d = cv::Mat::zeros(length, 1, CV_64F);
  for (int i = 0; i < std::min(c.num_dist, length); ++i) d.at<double>(i) = c.dist[i];
  return d;
}

// Chessboard detections may number the board from either end; the right view of a pair is turned to match the
// left one (the two cameras of a rig see the board from nearly the same side).
BoardView AlignedRight(const BoardView& left, const BoardView& right, const BoardSpec& spec) {
  if (spec.type != BoardType::kChessboard || left.image_points.size() < 2 || right.image_points.size() < 2)
    return right;
  const cv::Point2f dl = left.image_points.back() - left.image_points.front();
  const cv::Point2f dr = right.image_points.back() - right.image_points.front();
  if (dl.dot(dr) >= 0) return right;
  BoardView turned = right;
  for (int& id : turned.ids) id = spec.CornerCount() - 1 - id;
  return turned;
}

}  // namespace

bool CameraCalibrationOptions::Check() const {
  return (num_dist == 4 || num_dist == 5 || num_dist == 8) && mad_factor > 0 && ratio_floor >= 1 &&
         abs_floor_px >= 0 && min_views >= 3;
}

StatusOr<MonoCalibrationResult> CalibrateMono(const std::vector<BoardView>& views, const BoardSpec& spec,
                                              cv::Size image_size, const CameraCalibrationOptions& options) {
  if (!options.Check()) throw std::invalid_argument("CalibrateMono: bad options");
  MonoCalibrationResult result;
  result.views_found = static_cast<int>(views.size());
  ObjectPoints object;
  ImagePoints image;
  for (const BoardView& v : views) {
    ViewQuality q;
    q.name = v.name;
    q.points = static_cast<int>(v.ids.size());
    if (q.points < kMinPointsPerView) {
      q.kept = false;
      q.reason = "too few corners (" + std::to_string(q.points) + " < " + std::to_string(kMinPointsPerView) + ")";
    }
    result.views.push_back(q);
  }
  const int usable = static_cast<int>(
      std::count_if(result.views.begin(), result.views.end(), [](const ViewQuality& q) { return q.kept; }));
  if (usable < options.min_views)
    return Status::Error("only " + std::to_string(usable) + " usable view" + (usable == 1 ? "" : "s") +
                         " of the board (need at least " + std::to_string(options.min_views) + ")");
  auto solve = [&](std::vector<size_t>* used) -> StatusOr<MonoSolve> {
    ObjectPoints obj;
    ImagePoints img;
    used->clear();
    for (size_t i = 0; i < views.size(); ++i) {
      if (!result.views[i].kept) continue;
      used->push_back(i);
      std::vector<cv::Point3f> o;
      for (int id : views[i].ids) o.push_back(spec.ObjectPoint(id));
      obj.push_back(o);
      img.push_back(views[i].image_points);
    }
    try {
      MonoSolve s = SolveMono(obj, img, image_size, options);
      if (!std::isfinite(s.rms)) return Status::Error("the calibration did not converge (RMS is not finite)");
      return s;
    } catch (const cv::Exception& e) {
      return Status::Error(std::string("OpenCV calibrateCamera failed: ") + e.err);
    }
  };
  std::vector<size_t> used;
  auto first = solve(&used);
  if (!first.ok()) return first.status();
  result.first_rms_px = first->rms;
  for (size_t k = 0; k < used.size(); ++k) result.views[used[k]].rms_px = first->per_view[k];
  // Outliers among the views of the first solve.
  std::vector<double> rms;
  std::vector<ViewQuality> subset;
  for (size_t i : used) {
    rms.push_back(result.views[i].rms_px);
    subset.push_back(result.views[i]);
  }
  result.outlier_threshold_px = MarkOutliers(rms, options, &subset);
  bool dropped = false;
  for (size_t k = 0; k < used.size(); ++k) {
    result.views[used[k]] = subset[k];
    dropped = dropped || !subset[k].kept;
  }
  MonoSolve final_solve = *first;
  if (dropped) {
    auto second = solve(&used);
    if (!second.ok()) return second.status();
    final_solve = *second;
    for (size_t k = 0; k < used.size(); ++k) result.views[used[k]].rms_px = final_solve.per_view[k];
  }
  auto camera = ToCamera(final_solve.K, final_solve.dist, image_size, options.num_dist);
  if (!camera.ok()) return camera.status();
  result.camera = *camera;
  result.rms_px = final_solve.rms;
  result.views_used = static_cast<int>(used.size());
  for (size_t k = 0; k < used.size(); ++k) {
    result.rvecs.emplace_back(final_solve.rvecs[k]);
    result.tvecs.emplace_back(final_solve.tvecs[k]);
  }
  return result;
}

Calibration StereoCalibrationResult::ToCalibration() const {
  Calibration c;
  c.left = left.camera;
  c.right = right.camera;
  c.right_from_left = right_from_left;
  if (!Q.empty()) {
    Eigen::Matrix4d q;
    cv::cv2eigen(Q, q);
    c.Q = q;
  }
  return c;
}

StatusOr<StereoCalibrationResult> CalibrateStereo(const std::vector<BoardView>& left_views,
                                                  const std::vector<BoardView>& right_views,
                                                  const std::vector<std::pair<BoardView, BoardView>>& pairs,
                                                  const BoardSpec& spec, cv::Size image_size,
                                                  const CameraCalibrationOptions& options) {
  if (!options.Check()) throw std::invalid_argument("CalibrateStereo: bad options");
  StereoCalibrationResult result;
  auto left = CalibrateMono(left_views, spec, image_size, options);
  if (!left.ok()) return left.status().WithContext("left camera");
  auto right = CalibrateMono(right_views, spec, image_size, options);
  if (!right.ok()) return right.status().WithContext("right camera");
  result.left = *left;
  result.right = *right;
  result.pairs_found = static_cast<int>(pairs.size());
  // The corners both views of a pair share.
  ObjectPoints all_object;
  ImagePoints all_left, all_right;
  for (const auto& [l, r_raw] : pairs) {
    const BoardView r = AlignedRight(l, r_raw, spec);
    std::map<int, cv::Point2f> right_by_id;
    for (size_t i = 0; i < r.ids.size(); ++i) right_by_id[r.ids[i]] = r.image_points[i];
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> pl, pr;
    for (size_t i = 0; i < l.ids.size(); ++i) {
      const auto it = right_by_id.find(l.ids[i]);
      if (it == right_by_id.end()) continue;
      o.push_back(spec.ObjectPoint(l.ids[i]));
      pl.push_back(l.image_points[i]);
      pr.push_back(it->second);
    }
    ViewQuality q;
    q.name = l.name == r.name ? l.name : l.name + " + " + r.name;
    q.points = static_cast<int>(o.size());
    if (q.points < kMinPointsPerView) {
      q.kept = false;
      q.reason = "too few corners seen in both views (" + std::to_string(q.points) + ")";
    }
    result.pairs.push_back(q);
    all_object.push_back(o);
    all_left.push_back(pl);
    all_right.push_back(pr);
  }
  auto count_kept = [&] {
    return static_cast<int>(
        std::count_if(result.pairs.begin(), result.pairs.end(), [](const ViewQuality& q) { return q.kept; }));
  };
  if (count_kept() < options.min_views)
    return Status::Error("only " + std::to_string(count_kept()) + " usable stereo pair" +
                         (count_kept() == 1 ? "" : "s") + " with the board in both views (need at least " +
                         std::to_string(options.min_views) + ")");
  const int dist_len = options.num_dist == 8 ? 8 : 5;
  cv::Mat K1 = KOf(result.left.camera), D1 = DistOf(result.left.camera, dist_len);
  cv::Mat K2 = KOf(result.right.camera), D2 = DistOf(result.right.camera, dist_len);
  int flags = cv::CALIB_FIX_INTRINSIC;
  if (options.num_dist == 8) flags |= cv::CALIB_RATIONAL_MODEL;
  cv::Mat R, T;
  std::vector<size_t> used;
  auto solve = [&]() -> StatusOr<std::vector<double>> {
    ObjectPoints obj;
    ImagePoints img1, img2;
    used.clear();
    for (size_t i = 0; i < result.pairs.size(); ++i) {
      if (!result.pairs[i].kept) continue;
      used.push_back(i);
      obj.push_back(all_object[i]);
      img1.push_back(all_left[i]);
      img2.push_back(all_right[i]);
    }
    cv::Mat E, F, per_view;
    try {
      result.rms_px = cv::stereoCalibrate(obj, img1, img2, K1, D1, K2, D2, image_size, R, T, E, F, per_view, flags,
                                          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
    } catch (const cv::Exception& e) {
      return Status::Error(std::string("OpenCV stereoCalibrate failed: ") + e.err);
    }
    if (!std::isfinite(result.rms_px)) return Status::Error("the stereo calibration did not converge");
    per_view.convertTo(per_view, CV_64F);
    std::vector<double> rms;
    for (int k = 0; k < per_view.rows; ++k) {
      const double a = per_view.at<double>(k, 0), b = per_view.at<double>(k, 1);
      rms.push_back(std::sqrt(0.5 * (a * a + b * b)));
    }
    return rms;
  };
  auto first = solve();
  if (!first.ok()) return first.status();
  std::vector<ViewQuality> subset;
  for (size_t k = 0; k < used.size(); ++k) {
    result.pairs[used[k]].rms_px = (*first)[k];
    subset.push_back(result.pairs[used[k]]);
  }
  result.outlier_threshold_px = MarkOutliers(*first, options, &subset);
  bool dropped = false;
  for (size_t k = 0; k < used.size(); ++k) {
    result.pairs[used[k]] = subset[k];
    dropped = dropped || !subset[k].kept;
  }
  if (dropped) {
    auto second = solve();
    if (!second.ok()) return second.status();
    for (size_t k = 0; k < used.size(); ++k) result.pairs[used[k]].rms_px = (*second)[k];
  }
  result.pairs_used = static_cast<int>(used.size());
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  R.convertTo(R, CV_64F);
  T.convertTo(T, CV_64F);
  cv::cv2eigen(R, r);
  for (int i = 0; i < 3; ++i) t(i) = T.at<double>(i);
  result.right_from_left = Rigid3(r, t);
  result.baseline_mm = t.norm();
  try {
    cv::stereoRectify(K1, D1, K2, D2, image_size, R, T, result.R1, result.R2, result.P1, result.P2, result.Q,
                      cv::CALIB_ZERO_DISPARITY, -1);
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("OpenCV stereoRectify failed: ") + e.err);
  }
  return result;
}

}  // namespace twinlabel
