#include "tracking/contour_snap.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "tracking/silhouette_edges.h"

namespace twinlabel {
namespace {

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

// The rotation vector (rad, reference camera frame) that turns the start's rotation into the pose's (pose = Exp *
// start for the rotation part, as the left perturbations of the snap).
Eigen::Vector3d RotationFromStart(const Rigid3& pose, const Rigid3& start) {
  const Eigen::AngleAxisd aa(pose.rotation * start.rotation.inverse());
  return aa.angle() * aa.axis();
}

// One snap from init_ref_from_twin. Rounds whose search half-length exceeds rotation_max_search_px move the
// translation only (infinity: the rotation moves in every round; 0: in none): wide searches take wrong edges, and a
// rotation fitted to them lands in another basin where the silhouette still fits.
StatusOr<ContourSnapResult> SnapViews(std::vector<SilhouetteEdgeView>& views, const Rigid3& init_ref_from_twin,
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
    std::vector<SilhouetteEdgeMatch> matches;
    const int sampled = FindSilhouetteEdgeMatches(views, pose, range, options, &matches);
    if (sampled < 12)
      return Status::Error(round == 0 ? "the twin's silhouette is not in the image at the initial pose"
                                      : "the twin left the image while snapping");
    result.sampled = sampled;
    result.matched = static_cast<int>(matches.size());
    if (matches.size() < 12) return Status::Error("too few contour points found a matching image edge");
    // The robust loss: Huber, constant beyond truncate_px when that is set.
    auto loss = [&](double e) {
      const bool truncated = options.truncate_px > 0 && std::abs(e) > options.truncate_px;
      return EdgeHuber(truncated ? options.truncate_px : e, options.huber_px);
    };
    auto residuals = [&](const Rigid3& T, std::vector<double>* r) {
      r->resize(matches.size());
      for (size_t i = 0; i < matches.size(); ++i) {
        const SilhouetteEdgeMatch& m = matches[i];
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
      for (double x : res) sum += loss(x);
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
        const SilhouetteEdgeMatch& m = matches[i];
        double at_pose = 0;  // the same as r[i], measured at this pose
        Eigen::Matrix<double, 1, 6> J;
        if (!SilhouetteEdgeResidual(views[m.view], pose, m, &at_pose, &J)) continue;
        const double e = r[i], a = std::abs(e);
        if (options.truncate_px > 0 && a > options.truncate_px) {
          cost += loss(e);
          continue;
        }
        const double w = a <= options.huber_px ? 1.0 : options.huber_px / a;
        H += w * J.transpose() * J;
        g += w * J.transpose() * e;
        cost += loss(e);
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
      for (double e : rc) new_cost += loss(e);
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
    for (const SilhouetteEdgeMatch& m : matches) {
      const SilhouetteEdgeView& view = views[m.view];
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
StatusOr<ContourSnapResult> SnapCandidates(std::vector<SilhouetteEdgeView>& views, const Rigid3& init,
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
    c.edge_misfit = SilhouetteEdgeMisfit(views, c.cam_from_twin, range, options);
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
  std::vector<SilhouetteEdgeView> views(1);
  if (Status s = PrepareSilhouetteEdgeView(image, camera, Rigid3::Identity(), twin, options, "image", &views[0]);
      !s.ok())
    return s;
  return SnapCandidates(views, init_cam_from_twin, options);
}

StatusOr<ContourSnapResult> SnapContourInViews(std::vector<SilhouetteEdgeView>& views,
                                               const Rigid3& init_ref_from_twin, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  if (views.empty()) return Status::Error("no view to snap in");
  for (const SilhouetteEdgeView& v : views)
    if (!v.twin_view) return Status::Error("a view to snap in was not prepared");
  return SnapCandidates(views, init_ref_from_twin, options);
}

StatusOr<ContourSnapResult> SnapContourStereo(const cv::Mat& left, const cv::Mat& right,
                                              const Calibration& calibration, const PatientTwin& twin,
                                              const Rigid3& init_cam_from_twin, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  if (!calibration.IsStereo()) return Status::Error("stereo contour snap needs a stereo calibration (R, T)");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  std::vector<SilhouetteEdgeView> views(2);
  if (Status s =
          PrepareSilhouetteEdgeView(left, calibration.left, Rigid3::Identity(), twin, options, "left", &views[0]);
      !s.ok())
    return s;
  if (Status s = PrepareSilhouetteEdgeView(right, *calibration.right, *calibration.right_from_left, twin, options,
                                           "right", &views[1]);
      !s.ok())
    return s;
  return SnapCandidates(views, init_cam_from_twin, options);
}

}  // namespace twinlabel
