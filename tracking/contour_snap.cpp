#include "tracking/contour_snap.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "tracking/twin_view.h"

namespace twinlabel {
namespace {

// A contour sample: its twin point and the outward image normal at its pixel.
struct ContourPoint {
  Eigen::Vector3d p_in_twin;
  Eigen::Vector2d normal;
};

float Bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return 0.f;
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// Outer-contour samples of the silhouette at the view's pose, lifted to the twin, with outward normals.
std::vector<ContourPoint> SampleContour(const TwinView& view, int samples) {
  cv::Mat mask = view.FeatureMask();
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  size_t total = 0;
  for (const auto& c : contours) total += c.size();
  std::vector<ContourPoint> out;
  if (total == 0) return out;
  cv::Mat soft;
  mask.convertTo(soft, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(soft, soft, cv::Size(0, 0), 2.0);
  cv::Mat gx, gy;
  cv::Sobel(soft, gx, CV_32F, 1, 0, 3);
  cv::Sobel(soft, gy, CV_32F, 0, 1, 3);
  const double step = std::max(1.0, static_cast<double>(total) / samples);
  double next = 0;
  size_t k = 0;
  for (const auto& c : contours)
    for (const cv::Point& q : c) {
      if (static_cast<double>(k++) < next) continue;
      next += step;
      // Skip the image border: the silhouette is cut there, not an edge of the organ.
      if (q.x < 2 || q.y < 2 || q.x >= mask.cols - 2 || q.y >= mask.rows - 2) continue;
      const Eigen::Vector2d n(-gx.at<float>(q), -gy.at<float>(q));  // inside -> outside
      if (n.norm() < 1e-6) continue;
      const auto lifted = view.Lift(cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)));
      if (!lifted) continue;
      out.push_back({*lifted, n.normalized()});
    }
  return out;
}

// Edge candidates along one normal: the step contrast (mean inside minus mean outside over `window` px each side)
// at each offset in [-range, range], where the image gradient there points along the normal.
struct EdgeSearch {
  double best_positive = std::nan(""), best_negative = std::nan("");  // offsets (px)
  double positive_score = 0, negative_score = 0;
};

EdgeSearch SearchEdge(const cv::Mat& grey, const cv::Mat& gx, const cv::Mat& gy, const Eigen::Vector2d& pixel,
                      const Eigen::Vector2d& normal, double range, int window, const ContourSnapOptions& o) {
  const int steps = static_cast<int>(std::ceil(range));
  const int n = 2 * (steps + window) + 1;
  std::vector<double> profile(static_cast<size_t>(n)), prefix(static_cast<size_t>(n) + 1, 0.0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = pixel + (i - steps - window) * normal;
    profile[static_cast<size_t>(i)] = Bilinear(grey, x.x(), x.y());
    prefix[static_cast<size_t>(i) + 1] = prefix[static_cast<size_t>(i)] + profile[static_cast<size_t>(i)];
  }
  EdgeSearch out;
  std::vector<double> contrast(static_cast<size_t>(2 * steps + 1), 0.0);
  for (int k = -steps; k <= steps; ++k) {
    const int c = k + steps + window;  // profile index of offset k
    const double inside = (prefix[static_cast<size_t>(c)] - prefix[static_cast<size_t>(c - window)]) / window;
    const double outside = (prefix[static_cast<size_t>(c + window + 1)] - prefix[static_cast<size_t>(c + 1)]) / window;
    contrast[static_cast<size_t>(k + steps)] = inside - outside;
  }
  auto refine = [&](int k) {  // parabola through the neighbouring |contrast|
    double offset = k;
    if (k > -steps && k < steps) {
      const double a = std::abs(contrast[static_cast<size_t>(k + steps - 1)]),
                   b = std::abs(contrast[static_cast<size_t>(k + steps)]),
                   c = std::abs(contrast[static_cast<size_t>(k + steps + 1)]);
      const double denom = a - 2 * b + c;
      if (denom < 0) offset += std::clamp(0.5 * (a - c) / denom, -0.5, 0.5);
    }
    return offset;
  };
  int best_pos = 0, best_neg = 0;
  for (int k = -steps; k <= steps; ++k) {
    const double v = contrast[static_cast<size_t>(k + steps)];
    if (std::abs(v) < o.min_gradient) continue;
    const Eigen::Vector2d x = pixel + k * normal;
    const Eigen::Vector2d g(Bilinear(gx, x.x(), x.y()), Bilinear(gy, x.x(), x.y()));
    if (std::abs(g.dot(normal)) < o.min_direction_cos * g.norm() || g.norm() < 1e-6) continue;
    if (v > out.positive_score) out.positive_score = v, best_pos = k, out.best_positive = 0;
    if (-v > out.negative_score) out.negative_score = -v, best_neg = k, out.best_negative = 0;
  }
  if (std::isfinite(out.best_positive)) out.best_positive = refine(best_pos);
  if (std::isfinite(out.best_negative)) out.best_negative = refine(best_neg);
  return out;
}

}  // namespace

StatusOr<ContourSnapResult> SnapContour(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                        const Rigid3& init_cam_from_twin, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  if (Status s = camera.Validate(); !s.ok()) return s;
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Status::Error("contour snap needs an 8-bit grey or BGR image");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else grey = image;
  grey.convertTo(grey, CV_32F);
  if (options.gradient_sigma_px > 0) cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.gradient_sigma_px);
  cv::Mat gx, gy;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);

  TwinViewOptions view_options;
  view_options.raster_scale = 1.0;
  view_options.erode_px = 0;
  view_options.structures = options.structures;
  TwinView view(camera, twin, view_options);

  ContourSnapResult result;
  Rigid3 pose = init_cam_from_twin;
  const int rounds = static_cast<int>(std::max<size_t>(options.search_px.size(), 1));
  for (int round = 0; round < rounds; ++round) {
    const double range = options.search_px[static_cast<size_t>(std::min<int>(round, options.search_px.size() - 1))];
    view.Render(pose);
    const std::vector<ContourPoint> contour = SampleContour(view, options.samples);
    if (contour.size() < 12)
      return Status::Error(round == 0 ? "the twin's silhouette is not in the image at the initial pose"
                                      : "the twin left the image while snapping");
    // Matches: the twin point and the edge pixel it should project onto, with the normal.
    // The twin is brighter or darker than its surround along most of its rim: the polarity with the larger total
    // contrast is kept for the round, so texture edges of the other sign are not taken.
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> normals, targets;
    std::vector<EdgeSearch> found(contour.size());
    std::vector<Eigen::Vector2d> pixels(contour.size());
    double positive = 0, negative = 0;
    for (size_t i = 0; i < contour.size(); ++i) {
      pixels[i] = camera.Project(pose * contour[i].p_in_twin);
      if (!pixels[i].allFinite()) continue;
      found[i] = SearchEdge(grey, gx, gy, pixels[i], contour[i].normal, range, options.contrast_window_px, options);
      positive += found[i].positive_score;
      negative += found[i].negative_score;
    }
    for (size_t i = 0; i < contour.size(); ++i) {
      const double offset = positive >= negative ? found[i].best_positive : found[i].best_negative;
      if (!pixels[i].allFinite() || !std::isfinite(offset)) continue;
      points.push_back(contour[i].p_in_twin);
      normals.push_back(contour[i].normal);
      targets.push_back(pixels[i] + offset * contour[i].normal);
    }
    result.sampled = static_cast<int>(contour.size());
    result.matched = static_cast<int>(points.size());
    if (points.size() < 12) return Status::Error("too few contour points found a matching image edge");
    auto residuals = [&](const Rigid3& T, std::vector<double>* r) {
      r->resize(points.size());
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector2d u = camera.Project(T * points[i]);
        (*r)[i] = u.allFinite() ? normals[i].dot(u - targets[i]) : 0.0;
      }
    };
    auto rms = [](const std::vector<double>& r) {
      double s = 0;
      for (double x : r) s += x * x;
      return r.empty() ? 0.0 : std::sqrt(s / static_cast<double>(r.size()));
    };
    std::vector<double> r;
    residuals(pose, &r);
    if (round == 0) result.rms_before_px = rms(r);
    const Rigid3 round_start = pose;
    for (int it = 0; it < options.gauss_newton_iterations; ++it) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      double cost = 0;
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d p = pose * points[i];
        if (!(p.z() > 1e-6)) continue;
        // d(pixel)/d(p) for the pinhole part; d(p)/d(rho, omega) = [I, -[p]x] for a left perturbation.
        Eigen::Matrix<double, 2, 3> dpi;
        dpi << camera.fx / p.z(), 0, -camera.fx * p.x() / (p.z() * p.z()), 0, camera.fy / p.z(),
            -camera.fy * p.y() / (p.z() * p.z());
        Eigen::Matrix<double, 3, 6> dp;
        dp.leftCols<3>().setIdentity();
        dp(0, 3) = 0, dp(0, 4) = p.z(), dp(0, 5) = -p.y();
        dp(1, 3) = -p.z(), dp(1, 4) = 0, dp(1, 5) = p.x();
        dp(2, 3) = p.y(), dp(2, 4) = -p.x(), dp(2, 5) = 0;
        const Eigen::Matrix<double, 1, 6> J = normals[i].transpose() * dpi * dp;
        const double e = r[i], a = std::abs(e);
        const double w = a <= options.huber_px ? 1.0 : options.huber_px / a;
        H += w * J.transpose() * J;
        g += w * J.transpose() * e;
        cost += a <= options.huber_px ? 0.5 * e * e : options.huber_px * (a - 0.5 * options.huber_px);
      }
      Eigen::Matrix<double, 6, 6> A = H;
      for (int d = 0; d < 6; ++d) A(d, d) += options.damping * H(d, d) + 1e-9;
      const Eigen::Matrix<double, 6, 1> delta = -A.ldlt().solve(g);
      if (!delta.allFinite()) break;
      const Rigid3 candidate = Rigid3::Exp(delta) * pose;
      std::vector<double> rc;
      residuals(candidate, &rc);
      double new_cost = 0;
      for (double e : rc) {
        const double a = std::abs(e);
        new_cost += a <= options.huber_px ? 0.5 * e * e : options.huber_px * (a - 0.5 * options.huber_px);
      }
      if (new_cost > cost) break;  // no further descent with these matches
      pose = candidate;
      r = rc;
      if (delta.head<3>().norm() < 1e-4 && delta.tail<3>().norm() < 1e-6) break;
    }
    result.rms_px = rms(r);
    result.rounds = round + 1;
    if (TranslationDistance(pose, round_start) < options.min_translation_step &&
        RotationDistance(pose, round_start) < options.min_rotation_step && round + 1 >= 2) {
      result.converged = true;
      break;
    }
  }
  result.cam_from_twin = pose;
  return result;
}

}  // namespace twinlabel
