#include "tracking/contour_snap.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <memory>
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

// One camera of the snap: its edge images and its pose relative to the reference (left) camera.
struct SnapView {
  CameraModel camera;
  Rigid3 view_from_ref;
  cv::Mat grey, gx, gy;  // CV_32F, smoothed
  std::unique_ptr<TwinView> twin_view;
};

Status PrepareView(const cv::Mat& image, const CameraModel& camera, const Rigid3& view_from_ref,
                   const PatientTwin& twin, const ContourSnapOptions& options, const char* which, SnapView* view) {
  if (Status s = camera.Validate(); !s.ok()) return s.WithContext(which);
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Status::Error(std::string(which) + ": contour snap needs an 8-bit grey or BGR image");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error(std::string(which) + ": the image is " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows) + " but the camera is " + std::to_string(camera.width) + "x" +
                         std::to_string(camera.height));
  view->camera = camera;
  view->view_from_ref = view_from_ref;
  if (image.channels() == 3) cv::cvtColor(image, view->grey, cv::COLOR_BGR2GRAY);
  else view->grey = image;
  view->grey.convertTo(view->grey, CV_32F);
  if (options.gradient_sigma_px > 0)
    cv::GaussianBlur(view->grey, view->grey, cv::Size(0, 0), options.gradient_sigma_px);
  cv::Sobel(view->grey, view->gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(view->grey, view->gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  TwinViewOptions view_options;
  view_options.raster_scale = 1.0;
  view_options.erode_px = 0;
  view_options.structures = options.structures;
  view->twin_view = std::make_unique<TwinView>(camera, twin, view_options);
  return Status::Ok();
}

// A match: a twin point, the view it was seen in, the edge pixel it should project onto and the normal there.
struct Match {
  size_t view;
  Eigen::Vector3d p_in_twin;
  Eigen::Vector2d normal, target;
};

double Huber(double e, double k) {
  const double a = std::abs(e);
  return a <= k ? 0.5 * e * e : k * (a - 0.5 * k);
}

// The rotation's least constrained axis and its standard deviation, from the normal matrix H (left perturbation:
// translation first, then rotation) with the translation marginalised (Schur complement).
void SetRotationConditioning(const Eigen::Matrix<double, 6, 6>& H, double weighted_sq, double weights,
                             ContourSnapResult* result) {
  const Eigen::Matrix3d Htt = H.topLeftCorner<3, 3>(), Htr = H.topRightCorner<3, 3>(), Hrr = H.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d S = Hrr - Htr.transpose() * Htt.ldlt().solve(Htr);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const double variance = weights > 6 ? weighted_sq / (weights - 6) : 1.0;  // px^2 per unit weight
  const double weakest = std::max(es.eigenvalues()(0), 1e-12);
  result->weakest_rotation_sigma_deg = std::sqrt(variance / weakest) * 180 / M_PI;
  result->weakest_rotation_axis = es.eigenvectors().col(0).normalized();
}

// The contour of the twin at `pose` in every view matched to image edges within `range` px along its normals.
// Returns the contour samples taken (all views).
int FindMatches(std::vector<SnapView>& views, const Rigid3& pose, double range, const ContourSnapOptions& options,
                std::vector<Match>* matches) {
  matches->clear();
  int sampled = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    SnapView& view = views[v];
    const Rigid3 view_from_twin = view.view_from_ref * pose;
    view.twin_view->Render(view_from_twin);
    const std::vector<ContourPoint> contour = SampleContour(*view.twin_view, options.samples);
    sampled += static_cast<int>(contour.size());
    // The twin is brighter or darker than its surround along most of its rim: the polarity with the larger
    // total contrast is kept for the view and round, so texture edges of the other sign are not taken.
    std::vector<EdgeSearch> found(contour.size());
    std::vector<Eigen::Vector2d> pixels(contour.size());
    double positive = 0, negative = 0;
    for (size_t i = 0; i < contour.size(); ++i) {
      pixels[i] = view.camera.Project(view_from_twin * contour[i].p_in_twin);
      if (!pixels[i].allFinite()) continue;
      found[i] = SearchEdge(view.grey, view.gx, view.gy, pixels[i], contour[i].normal, range,
                            options.contrast_window_px, options);
      positive += found[i].positive_score;
      negative += found[i].negative_score;
    }
    for (size_t i = 0; i < contour.size(); ++i) {
      const double offset = positive >= negative ? found[i].best_positive : found[i].best_negative;
      if (!pixels[i].allFinite() || !std::isfinite(offset)) continue;
      matches->push_back({v, contour[i].p_in_twin, contour[i].normal, pixels[i] + offset * contour[i].normal});
    }
  }
  return sampled;
}

// How badly the silhouette at `pose` misses the image edges: the mean robust cost over all contour samples of the
// edge distance within `range` px, a sample without an edge there costing as much as one at the range's end.
// Lower is better; the same measure for every candidate pose of a snap.
double EdgeMisfit(std::vector<SnapView>& views, const Rigid3& pose, double range, const ContourSnapOptions& options) {
  std::vector<Match> matches;
  const int sampled = FindMatches(views, pose, range, options, &matches);
  if (sampled == 0) return std::numeric_limits<double>::infinity();
  double cost = static_cast<double>(sampled - static_cast<int>(matches.size())) * Huber(range, options.huber_px);
  for (const Match& m : matches) {
    const Eigen::Vector2d u = views[m.view].camera.Project(views[m.view].view_from_ref * (pose * m.p_in_twin));
    cost += Huber(m.normal.dot(u - m.target), options.huber_px);
  }
  return cost / sampled;
}

// The rotation vector (rad, reference camera frame) that turns the start's rotation into the pose's (pose = Exp *
// start for the rotation part, as the left perturbations of the snap).
Eigen::Vector3d RotationFromStart(const Rigid3& pose, const Rigid3& start) {
  const Eigen::AngleAxisd aa(pose.rotation * start.rotation.inverse());
  return aa.angle() * aa.axis();
}

// One snap from init_ref_from_twin. Rounds whose search half-length exceeds rotation_max_search_px move the
// translation only (infinity: the rotation moves in every round; 0: in none): wide searches take wrong edges, and a
// rotation fitted to them lands in another basin where the silhouette still fits.
StatusOr<ContourSnapResult> SnapViews(std::vector<SnapView>& views, const Rigid3& init_ref_from_twin,
                                      const ContourSnapOptions& options,
                                      double rotation_max_search_px = std::numeric_limits<double>::infinity()) {
  ContourSnapResult result;
  Rigid3 pose = init_ref_from_twin;  // reference (left) camera from twin
  const int rounds = static_cast<int>(options.search_px.size()) + options.extra_rounds;
  std::vector<Rigid3> round_starts;  // the pose at the start of each round
  std::vector<double> improvements;  // each round's relative decrease of the robust cost with its matches
  int final_rounds = 0;              // consecutive rounds at the final search range, up to now
  for (int round = 0; round < rounds; ++round) {
    const double range = options.search_px[static_cast<size_t>(std::min<int>(round, options.search_px.size() - 1))];
    const bool rotate = range <= rotation_max_search_px;
    std::vector<Match> matches;
    const int sampled = FindMatches(views, pose, range, options, &matches);
    if (sampled < 12)
      return Status::Error(round == 0 ? "the twin's silhouette is not in the image at the initial pose"
                                      : "the twin left the image while snapping");
    result.sampled = sampled;
    result.matched = static_cast<int>(matches.size());
    if (matches.size() < 12) return Status::Error("too few contour points found a matching image edge");
    auto residuals = [&](const Rigid3& T, std::vector<double>* r) {
      r->resize(matches.size());
      for (size_t i = 0; i < matches.size(); ++i) {
        const Match& m = matches[i];
        const Eigen::Vector2d u = views[m.view].camera.Project(views[m.view].view_from_ref * (T * m.p_in_twin));
        (*r)[i] = u.allFinite() ? m.normal.dot(u - m.target) : 0.0;
      }
    };
    auto rms = [](const std::vector<double>& r) {
      double sum = 0;
      for (double x : r) sum += x * x;
      return r.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(r.size()));
    };
    auto robust_cost = [&](const std::vector<double>& res) {
      double sum = 0;
      for (double x : res) sum += Huber(x, options.huber_px);
      return sum;
    };
    std::vector<double> r;
    residuals(pose, &r);
    if (round == 0) result.rms_before_px = rms(r);
    const double cost_at_start = robust_cost(r);
    const Rigid3 round_start = pose;
    Eigen::Matrix<double, 6, 6> last_H = Eigen::Matrix<double, 6, 6>::Zero();
    double last_weighted_sq = 0, last_weights = 0;
    for (int it = 0; it < options.gauss_newton_iterations; ++it) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      double weighted_sq = 0, weights = 0;
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      double cost = 0;
      for (size_t i = 0; i < matches.size(); ++i) {
        const Match& m = matches[i];
        const SnapView& view = views[m.view];
        const Eigen::Vector3d q = pose * m.p_in_twin;       // reference camera
        const Eigen::Vector3d p = view.view_from_ref * q;   // this view's camera
        if (!(p.z() > 1e-6)) continue;
        // d(pixel)/d(p) for the pinhole part; d(q)/d(rho, omega) = [I, -[q]x] for a left perturbation of the
        // reference pose, and d(p)/d(q) = R_view_from_ref.
        Eigen::Matrix<double, 2, 3> dpi;
        dpi << view.camera.fx / p.z(), 0, -view.camera.fx * p.x() / (p.z() * p.z()), 0, view.camera.fy / p.z(),
            -view.camera.fy * p.y() / (p.z() * p.z());
        Eigen::Matrix<double, 3, 6> dq;
        dq.leftCols<3>().setIdentity();
        dq(0, 3) = 0, dq(0, 4) = q.z(), dq(0, 5) = -q.y();
        dq(1, 3) = -q.z(), dq(1, 4) = 0, dq(1, 5) = q.x();
        dq(2, 3) = q.y(), dq(2, 4) = -q.x(), dq(2, 5) = 0;
        const Eigen::Matrix<double, 1, 6> J = m.normal.transpose() * dpi * view.view_from_ref.RotationMatrix() * dq;
        const double e = r[i], a = std::abs(e);
        const double w = a <= options.huber_px ? 1.0 : options.huber_px / a;
        H += w * J.transpose() * J;
        g += w * J.transpose() * e;
        cost += Huber(e, options.huber_px);
        weighted_sq += w * e * e;
        weights += w;
      }
      last_H = H;
      last_weighted_sq = weighted_sq;
      last_weights = weights;
      // In the translation-first snaps, a prior toward the start's rotation weighted like the matched residuals: it
      // shows only in the directions the edges barely fix (where the snap would otherwise turn on a few wrong
      // matches). The plain snap has none, so a candidate that fits the edges freely is always among the choices.
      const double prior = options.rotation_prior_deg > 0 && std::isfinite(rotation_max_search_px)
                               ? weights / std::pow(options.rotation_prior_deg * M_PI / 180, 2) : 0.0;
      const Eigen::Vector3d turned = RotationFromStart(pose, init_ref_from_twin);
      cost += 0.5 * prior * turned.squaredNorm();
      g.tail<3>() += prior * turned;
      H.bottomRightCorner<3, 3>() += prior * Eigen::Matrix3d::Identity();
      Eigen::Matrix<double, 6, 6> A = H;
      for (int d = 0; d < 6; ++d) A(d, d) += options.damping * H(d, d) + 1e-9;
      Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
      if (rotate) delta = -A.ldlt().solve(g);
      else delta.head<3>() = -A.topLeftCorner<3, 3>().ldlt().solve(g.head<3>());
      if (!delta.allFinite()) break;
      const Rigid3 candidate = Rigid3::Exp(delta) * pose;
      std::vector<double> rc;
      residuals(candidate, &rc);
      double new_cost = 0;
      for (double e : rc) new_cost += Huber(e, options.huber_px);
      new_cost += 0.5 * prior * RotationFromStart(candidate, init_ref_from_twin).squaredNorm();
      if (new_cost > cost) break;  // no further descent with these matches
      pose = candidate;
      r = rc;
      if (delta.head<3>().norm() < 1e-4 && delta.tail<3>().norm() < 1e-6) break;
    }
    result.rms_px = rms(r);
    result.rounds = round + 1;
    SetRotationConditioning(last_H, last_weighted_sq, last_weights, &result);
    // The fit has stopped improving when, over the last converged_rounds rounds, all at the final search range
    // with fresh matches each, the pose moved the matched contour points along their normals by less than
    // min_step_px net (sliding along the contour is invisible to the edges; the matches' own jitter moves the pose
    // a few tenths of a pixel back and forth) and lowered the robust edge cost by less than
    // min_relative_improvement per round on average.
    const bool final_range = range == options.search_px.back() && (rotate || rotation_max_search_px <= 0);
    round_starts.push_back(round_start);
    improvements.push_back(cost_at_start > 0 ? (cost_at_start - robust_cost(r)) / cost_at_start : 0.0);
    final_rounds = final_range ? final_rounds + 1 : 0;
    const int window = std::min<int>(options.converged_rounds, static_cast<int>(round_starts.size()));
    const Rigid3& window_start = round_starts[round_starts.size() - static_cast<size_t>(window)];
    double motion_sq = 0;
    for (const Match& m : matches) {
      const SnapView& view = views[m.view];
      const Eigen::Vector2d a = view.camera.Project(view.view_from_ref * (window_start * m.p_in_twin));
      const Eigen::Vector2d b = view.camera.Project(view.view_from_ref * (pose * m.p_in_twin));
      if (a.allFinite() && b.allFinite()) motion_sq += std::pow(m.normal.dot(b - a), 2);
    }
    result.last_step_px = std::sqrt(motion_sq / static_cast<double>(matches.size()));
    result.last_step_mm = TranslationDistance(pose, window_start);
    result.last_step_deg = RotationDistance(pose, window_start) * 180 / M_PI;
    double improvement = 0;
    for (int k = 0; k < window; ++k) improvement += improvements[improvements.size() - 1 - static_cast<size_t>(k)];
    result.last_relative_improvement = improvement / window;
    result.window_rounds = std::min(final_rounds, options.converged_rounds);
    result.converged = final_rounds >= options.converged_rounds && result.last_step_px < options.min_step_px &&
                       result.last_relative_improvement < options.min_relative_improvement;
    // The schedule's rounds all run (coarse to fine); extra rounds at the last range run only until converged.
    if (result.converged && round + 1 >= static_cast<int>(options.search_px.size())) break;
  }
  result.cam_from_twin = pose;
  return result;
}

// The snap of options.search_px and, for each options.translation_first_px, the same with the rotation held in the
// rounds searching wider than that. Each is scored by EdgeMisfit at the last round's search range; of those within
// options.misfit_tolerance of the best, the one that turned least from the start wins: the edges did not ask for
// the larger turn.
StatusOr<ContourSnapResult> SnapCandidates(std::vector<SnapView>& views, const Rigid3& init,
                                           const ContourSnapOptions& options) {
  auto plain = SnapViews(views, init, options);
  if (options.translation_first_px.empty()) return plain;
  const double range = options.search_px.back();
  std::vector<ContourSnapResult> candidates;
  if (plain.ok()) candidates.push_back(*plain);
  for (double hold_px : options.translation_first_px) {
    auto held = SnapViews(views, init, options, hold_px);
    if (held.ok()) candidates.push_back(*held);
  }
  if (candidates.empty()) return plain;
  double best_misfit = std::numeric_limits<double>::infinity();
  for (ContourSnapResult& c : candidates) {
    c.edge_misfit = EdgeMisfit(views, c.cam_from_twin, range, options);
    best_misfit = std::min(best_misfit, c.edge_misfit);
  }
  const ContourSnapResult* chosen = nullptr;
  for (const ContourSnapResult& c : candidates) {
    if (c.edge_misfit > best_misfit * (1 + options.misfit_tolerance)) continue;
    if (!chosen || RotationDistance(c.cam_from_twin, init) < RotationDistance(chosen->cam_from_twin, init)) chosen = &c;
  }
  return *chosen;
}

}  // namespace

StatusOr<ContourSnapResult> SnapContour(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                        const Rigid3& init_cam_from_twin, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  std::vector<SnapView> views(1);
  if (Status s = PrepareView(image, camera, Rigid3::Identity(), twin, options, "image", &views[0]); !s.ok()) return s;
  return SnapCandidates(views, init_cam_from_twin, options);
}

StatusOr<ContourSnapResult> SnapContourStereo(const cv::Mat& left, const cv::Mat& right,
                                              const Calibration& calibration, const PatientTwin& twin,
                                              const Rigid3& init_cam_from_twin, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  if (!calibration.IsStereo()) return Status::Error("stereo contour snap needs a stereo calibration (R, T)");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  std::vector<SnapView> views(2);
  if (Status s = PrepareView(left, calibration.left, Rigid3::Identity(), twin, options, "left", &views[0]); !s.ok())
    return s;
  if (Status s = PrepareView(right, *calibration.right, *calibration.right_from_left, twin, options, "right",
                             &views[1]);
      !s.ok())
    return s;
  return SnapCandidates(views, init_cam_from_twin, options);
}

}  // namespace twinlabel
