#include "tracking/view_database.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "tracking/frame_content.h"
#include "tracking/hamming_matcher.h"

namespace twinlabel {
namespace {

// Inliers re-aligned per found pose at most (spread evenly over them): a pose from 120 sub-pixel points is as good
// as from all, and each refinement is a small Gauss-Newton search.
constexpr size_t kMaxRefined = 120;
constexpr int kThumbWidth = 32;
constexpr int kThumbHeight = 24;

cv::Mat WithoutExcluded(cv::Mat mask, const cv::Mat& exclude) {
  if (exclude.empty()) return mask;
  if (exclude.size() != mask.size()) throw std::invalid_argument("ViewDatabase: exclusion mask of another size");
  mask.setTo(cv::Scalar(0), exclude);
  return mask;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Extent of the points over the extent of the twin's silhouette (0/255 mask), the smaller of the two sides.
double Spread(const std::vector<TemplatedPoint>& points, const cv::Mat& silhouette) {
  const cv::Rect box = cv::boundingRect(silhouette);
  if (points.empty() || box.area() <= 0) return 0.0;
  float x0 = points[0].pixel.x, x1 = x0, y0 = points[0].pixel.y, y1 = y0;
  for (const TemplatedPoint& p : points) {
    x0 = std::min(x0, p.pixel.x);
    x1 = std::max(x1, p.pixel.x);
    y0 = std::min(y0, p.pixel.y);
    y1 = std::max(y1, p.pixel.y);
  }
  return std::min((x1 - x0) / box.width, (y1 - y0) / box.height);
}

// Standard deviation (mm) of the displacement PoseDifferenceMm would measure between the pose solved from these
// correspondences and the true one, from the Gauss-Newton covariance sigma^2 (J^T J)^-1 of a 6-DOF pose perturbation
// (rotation, translation applied in the camera frame), with sigma the robust spread of the reprojection errors.
double PoseSigmaMm(const Rigid3& cam_from_twin, const std::vector<Eigen::Vector3d>& points,
                   const std::vector<double>& errors_px, const std::vector<int>& inliers, const Eigen::Matrix3d& K,
                   const Eigen::Vector3d& pivot_in_twin, double radius_mm) {
  if (inliers.size() < 6) return 0.0;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  std::vector<double> e;
  for (int i : inliers) {
    const Eigen::Vector3d X = cam_from_twin * points[static_cast<size_t>(i)];
    if (X.z() <= 1e-6) continue;
    Eigen::Matrix<double, 2, 3> du;
    const double iz = 1.0 / X.z();
    du << K(0, 0) * iz, 0, -K(0, 0) * X.x() * iz * iz, 0, K(1, 1) * iz, -K(1, 1) * X.y() * iz * iz;
    Eigen::Matrix<double, 3, 6> dX;
    dX << 0, X.z(), -X.y(), 1, 0, 0, -X.z(), 0, X.x(), 0, 1, 0, X.y(), -X.x(), 0, 0, 0, 1;
    const Eigen::Matrix<double, 2, 6> J = du * dX;
    H += J.transpose() * J;
    e.push_back(errors_px[static_cast<size_t>(i)]);
  }
  if (e.size() < 6) return 0.0;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  // The median of |error| of a 2-D Gaussian residual is 1.18 sigma; never below a hundredth of a pixel.
  const double sigma = std::max(0.01, e[e.size() / 2] / 1.18);
  const Eigen::Matrix<double, 6, 6> cov = sigma * sigma * H.inverse();
  if (!cov.allFinite()) return 0.0;
  const Eigen::Vector3d P = cam_from_twin * pivot_in_twin;
  Eigen::Matrix<double, 3, 6> dP;
  dP << 0, P.z(), -P.y(), 1, 0, 0, -P.z(), 0, P.x(), 0, 1, 0, P.y(), -P.x(), 0, 0, 0, 1;
  const double var_t = (dP * cov * dP.transpose()).trace();
  const double r = radius_mm * M_PI / 4.0;
  const double var_r = cov.block<3, 3>(0, 0).trace() * r * r;
  return std::sqrt(std::max(0.0, var_t + var_r));
}

}  // namespace

bool ViewDatabaseOptions::Check() const {
  return orb_features > 0 && fast_threshold > 0 && max_views >= 1 && min_view_confidence >= 0 &&
         min_view_confidence <= 1 && min_view_spacing >= 1 && min_sharpness_ratio >= 0 && shortlist >= 1 && match_ratio > 0 && match_ratio <= 1 &&
         min_inliers >= 4 && min_inlier_share >= 0 && min_inlier_share <= 1 && max_median_px > 0 && min_spread >= 0 &&
         min_visible_fraction >= 0 && keyframe_preference >= 0 && keyframe_preference <= 1 && refine.Check() &&
         closure_min_inliers >= 4 && closure_max_median_px > 0 &&
         closure_min_spread >= 0 && pnp.Check() && view.Check();
}

ViewDatabase::ViewDatabase(const CameraModel& camera, const PatientTwin& twin, const ViewDatabaseOptions& options)
    : camera_(camera), K_(camera.K()), twin_(twin), options_(options), view_(camera, twin, options.view) {
  if (!options_.Check()) throw std::invalid_argument("ViewDatabase: invalid ViewDatabaseOptions");
  orb_ = cv::ORB::create(options_.orb_features, 1.2f, 8, 19, 0, 2, cv::ORB::HARRIS_SCORE, 31, options_.fast_threshold);
}

cv::Mat ViewDatabase::Thumbnail(const cv::Mat& gray) const {
  cv::Mat small, f;
  cv::resize(gray, small, cv::Size(kThumbWidth, kThumbHeight), 0, 0, cv::INTER_AREA);
  small.convertTo(f, CV_32F);
  f -= cv::mean(f)[0];
  const double norm = cv::norm(f);
  if (norm > 1e-6) f /= norm;
  return f;
}

bool ViewDatabase::WantsView(int64_t frame, double confidence) const {
  if (confidence < options_.min_view_confidence) return false;
  for (const View& v : views_)
    if (std::llabs(v.frame - frame) < options_.min_view_spacing) return false;
  return true;
}

bool ViewDatabase::AddView(const cv::Mat& gray, const Rigid3& cam_from_twin, int64_t frame, bool keyframe,
                           const cv::Mat& exclude, double contrast) {
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height)
    throw std::invalid_argument("ViewDatabase::AddView: a grey image of the camera's size is needed");
  view_.Render(cam_from_twin);
  const cv::Mat mask = WithoutExcluded(view_.FeatureMask(), exclude);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb_->detectAndCompute(gray, mask, keypoints, descriptors);
  View v;
  v.frame = frame;
  v.keyframe = keyframe;
  v.cam_from_twin = cam_from_twin;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    if (auto p = view_.LiftSurface(keypoints[i].pt)) {
      v.points.push_back(p->p_in_twin);
      v.normals.push_back(p->normal_in_twin);
      v.pixels.push_back(keypoints[i].pt);
      v.descriptors.push_back(descriptors.row(static_cast<int>(i)));
    }
  }
  if (static_cast<int>(v.points.size()) < options_.min_inliers) return false;
  v.image = std::make_shared<const cv::Mat>(gray.clone());
  v.thumbnail = Thumbnail(gray);
  v.sharpness = MeasureFrameContent(gray).sharpness;
  v.contrast = contrast;
  v.serial = ++added_;
  for (auto it = views_.begin(); it != views_.end(); ++it) {
    if (it->frame != frame) continue;
    v.keyframe = v.keyframe || it->keyframe;
    *it = std::move(v);
    return true;
  }
  if (static_cast<int>(views_.size()) >= options_.max_views) {
    // The tracked view farthest in time from the new one goes: a pass needs the views of where it is heading (the
    // other direction stored those), not of where it came from. (Dropping the lowest frame first made a backward
    // pass evict exactly the forward pass's views ahead of it.)
    auto farthest = views_.end();
    for (auto it = views_.begin(); it != views_.end(); ++it)
      if (!it->keyframe &&
          (farthest == views_.end() || std::llabs(it->frame - frame) > std::llabs(farthest->frame - frame)))
        farthest = it;
    if (farthest == views_.end()) return false;  // only keyframe views: keep them
    views_.erase(farthest);
  }
  views_.push_back(std::move(v));
  return true;
}

StatusOr<Reacquisition> ViewDatabase::Verify(const PnpResult& pnp, const std::vector<Eigen::Vector2d>& raw_pixels,
                                             int matches, ViewSearchProfile& profile) {
  const int inliers = static_cast<int>(pnp.inliers.size());
  if (inliers < options_.min_inliers)
    return Status::Error(std::to_string(inliers) + " inliers (" + std::to_string(options_.min_inliers) + " needed)");
  if (inliers < options_.min_inlier_share * matches)
    return Status::Error(std::to_string(inliers) + " inliers of " + std::to_string(matches) + " matches");
  if (pnp.median_reprojection_px > options_.max_median_px)
    return Status::Error("median reprojection " + std::to_string(pnp.median_reprojection_px) + " px");
  Reacquisition r;
  r.cam_from_twin = pnp.cam_from_twin;
  r.matches = matches;
  r.inliers = inliers;
  r.median_px = pnp.median_reprojection_px;
  r.visible_fraction = view_.InViewFraction(pnp.cam_from_twin);
  if (r.visible_fraction < options_.min_visible_fraction) return Status::Error("the twin is out of view at the pose");
  // The inliers must cover the organ, not a small patch of it (a patch of similar texture elsewhere matches a few
  // features that agree on a wrong pose).
  StageTimer timer;
  ++profile.verify_renders;
  view_.Render(pnp.cam_from_twin);
  verified_mask_ = view_.FeatureMask();  // Refine measures the refined spread on it
  timer.Lap(&profile.render_ms);
  const cv::Mat& mask = verified_mask_;
  const cv::Rect silhouette = cv::boundingRect(mask);
  if (silhouette.area() <= 0) return Status::Error("the twin covers no pixel at the pose");
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  int inside = 0;
  for (int i : pnp.inliers) {
    const Eigen::Vector2d& p = raw_pixels[static_cast<size_t>(i)];
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
    const int px = static_cast<int>(std::lround(p.x())), py = static_cast<int>(std::lround(p.y()));
    if (px >= 0 && py >= 0 && px < mask.cols && py < mask.rows && mask.at<uint8_t>(py, px)) ++inside;
  }
  r.spread = std::min((x1 - x0) / silhouette.width, (y1 - y0) / silhouette.height);
  if (r.spread < options_.min_spread)
    return Status::Error("the inliers cover " + std::to_string(static_cast<int>(100 * r.spread)) + "% of the twin");
  // The matched twin points must land on the twin's visible surface at the pose.
  if (inside < 0.8 * inliers) return Status::Error("the inliers fall off the twin's silhouette at the pose");
  return r;
}

bool ViewDatabase::Refine(const View& view, const cv::Mat& gray, Candidate& c, ViewSearchProfile& profile) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<TemplatedPoint> matched;
  std::vector<double> contrasts;
  const size_t n = c.inliers.size();
  const size_t take = std::min(n, kMaxRefined);
  for (size_t j = 0; j < take; ++j) {
    const size_t k = static_cast<size_t>(c.inliers[j * n / take]);
    const size_t t = static_cast<size_t>(c.train[k]);
    auto tmpl = std::make_shared<FeatureTemplate>();
    tmpl->image = view.image;
    tmpl->pixel = Eigen::Vector2d(view.pixels[t].x, view.pixels[t].y);
    tmpl->normal_in_twin = view.normals[t];
    tmpl->cam_from_twin = view.cam_from_twin;
    tmpl->contrast = view.contrast;
    const Eigen::Vector2d start = camera_.Project(c.found.cam_from_twin * c.points[k]);
    double relative = 0;
    ++profile.refined;
    const std::optional<Eigen::Vector2d> x = RefineAgainstTemplate(gray, start, *tmpl, c.points[k],
                                                                   c.found.cam_from_twin, camera_, options_.refine,
                                                                   &relative);
    if (!x) continue;
    contrasts.push_back(relative * view.contrast);
    points.push_back(c.points[k]);
    pixels.push_back(camera_.HasDistortion() ? camera_.UndistortPixel(*x) : *x);
    matched.push_back({cv::Point2f(static_cast<float>(x->x()), static_cast<float>(x->y())), c.points[k], tmpl});
  }
  if (static_cast<int>(points.size()) < options_.min_inliers) return false;
  PnpOptions o = options_.pnp;
  o.ransac_threshold_px = std::min(o.ransac_threshold_px, 1.0);
  o.prior_inlier_fraction_to_skip_ransac = 0.5;
  StatusOr<PnpResult> pnp = SolvePnpPose(points, pixels, K_, c.found.cam_from_twin, o);
  if (!pnp.ok() || static_cast<int>(pnp->inliers.size()) < options_.min_inliers) return false;
  c.found.cam_from_twin = pnp->cam_from_twin;
  c.found.median_px = pnp->median_reprojection_px;
  c.found.refined = static_cast<int>(pnp->inliers.size());
  c.found.points.clear();
  for (int i : pnp->inliers) c.found.points.push_back(matched[static_cast<size_t>(i)]);
  c.found.refined_spread = Spread(c.found.points, verified_mask_);
  c.found.contrast = Median(contrasts);
  c.found.sigma_mm = PoseSigmaMm(pnp->cam_from_twin, points, pnp->errors_px, pnp->inliers, K_, twin_.Centroid(),
                                 std::max(1.0, 0.5 * twin_.Bounds().Diagonal()));
  return true;
}

StatusOr<Reacquisition> ViewDatabase::Search(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                             const std::vector<size_t>& views, const cv::Mat& gray,
                                             ViewSearchProfile& profile) {
  // The query's pixels undistorted once each, when first matched (views share them).
  std::vector<Eigen::Vector2d> undistorted(keypoints.size());
  std::vector<char> undistorted_done(keypoints.size(), 0);
  std::vector<std::vector<cv::DMatch>> knn;
  // Matching, view by view; then RANSAC PnP of the views with enough matches, in parallel (each is a function of
  // the query and its view alone); then verification and refinement in the views' order, which share the twin's
  // rendering: the same results as one view after the other.
  StageTimer timer;
  std::vector<Candidate> candidates(views.size());
  std::vector<std::vector<Eigen::Vector2d>> pixels(views.size());
  std::vector<size_t> to_solve;
  for (size_t k = 0; k < views.size(); ++k) {
    const View& v = views_[views[k]];
    ++profile.views_matched;
    MatchHammingKnn2(descriptors, v.descriptors, &knn);
    Candidate& c = candidates[k];
    for (const auto& m : knn) {
      if (m.empty()) continue;
      if (m.size() == 2 && m[0].distance > options_.match_ratio * m[1].distance) continue;
      const size_t q = static_cast<size_t>(m[0].queryIdx);
      const cv::Point2f& kp = keypoints[q].pt;
      const Eigen::Vector2d r(kp.x, kp.y);
      c.points.push_back(v.points[static_cast<size_t>(m[0].trainIdx)]);
      c.train.push_back(m[0].trainIdx);
      c.raw.push_back(r);
      if (!undistorted_done[q]) {
        undistorted[q] = camera_.HasDistortion() ? camera_.UndistortPixel(r) : r;
        undistorted_done[q] = 1;
      }
      pixels[k].push_back(undistorted[q]);
    }
    if (static_cast<int>(c.points.size()) >= options_.min_inliers) to_solve.push_back(k);
  }
  timer.Lap(&profile.match_ms);
  std::vector<std::optional<StatusOr<PnpResult>>> solved(views.size());
  profile.pnp_solved += static_cast<int64_t>(to_solve.size());
  const auto solve = [&](size_t k) {
    solved[k] = SolvePnpPoseWithoutPrior(candidates[k].points, pixels[k], K_, options_.pnp, options_.ap3p_ransac);
  };
  if (options_.parallel_views && to_solve.size() > 1) {
    cv::parallel_for_(cv::Range(0, static_cast<int>(to_solve.size())), [&](const cv::Range& range) {
      for (int j = range.start; j < range.end; ++j) solve(to_solve[static_cast<size_t>(j)]);
    });
  } else {
    for (size_t k : to_solve) solve(k);
  }
  timer.Lap(&profile.pnp_ms);

  std::string why = "no view matched";
  std::optional<Reacquisition> best_tracked, best_key;
  for (size_t k = 0; k < views.size(); ++k) {
    const View& v = views_[views[k]];
    Candidate& c = candidates[k];
    const int matches = static_cast<int>(c.points.size());
    if (matches < options_.min_inliers) {
      why = "view of frame " + std::to_string(v.frame) + ": " + std::to_string(matches) + " matches";
      continue;
    }
    const StatusOr<PnpResult>& pnp = *solved[k];
    if (!pnp.ok()) {
      why = "view of frame " + std::to_string(v.frame) + ": " + pnp.status().message();
      continue;
    }
    const double render_before = profile.render_ms;
    StatusOr<Reacquisition> verified = Verify(*pnp, c.raw, matches, profile);
    timer.Lap(&profile.verify_ms);
    profile.verify_ms -= profile.render_ms - render_before;  // the rendering is its own stage
    if (!verified.ok()) {
      why = "view of frame " + std::to_string(v.frame) + ": " + verified.status().message();
      continue;
    }
    c.found = *verified;
    c.found.view_frame = v.frame;
    c.found.keyframe_view = v.keyframe;
    c.inliers = pnp->inliers;
    ++profile.verified;
    if (options_.refine_matches) Refine(v, gray, c, profile);
    timer.Lap(&profile.refine_ms);
    std::optional<Reacquisition>& slot = v.keyframe ? best_key : best_tracked;
    if (!slot || c.found.inliers > slot->inliers) slot = c.found;
  }
  if (best_key && (!best_tracked || best_key->inliers >= options_.keyframe_preference * best_tracked->inliers))
    return *best_key;
  if (best_tracked) return *best_tracked;
  return Status::Error("re-acquisition failed (" + why + ")");
}

StatusOr<Reacquisition> ViewDatabase::Reacquire(const cv::Mat& gray, const cv::Mat& exclude) {
  if (views_.empty()) return Status::Error("no views to re-acquire from");
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height)
    throw std::invalid_argument("ViewDatabase::Reacquire: a grey image of the camera's size is needed");
  ViewSearchProfile profile;
  profile.searches = 1;
  StageTimer timer;
  StatusOr<Reacquisition> found = ReacquireTimed(gray, exclude, profile);
  timer.Lap(&profile.total_ms);
  reacquire_profile_.Add(profile);
  AddToGlobalViewSearchProfile(ViewSearchKind::kReacquire, profile);
  return found;
}

StatusOr<Reacquisition> ViewDatabase::ReacquireTimed(const cv::Mat& gray, const cv::Mat& exclude,
                                                     ViewSearchProfile& profile) {
  StageTimer timer;
  std::vector<double> sharpness;
  for (const View& v : views_) sharpness.push_back(v.sharpness);
  const double reference = Median(sharpness);
  const double query_sharpness = MeasureFrameContent(gray).sharpness;
  timer.Lap(&profile.screen_ms);
  if (query_sharpness < options_.min_sharpness_ratio * reference) {
    ++profile.screened_out;
    return Status::Error("the image is too hazy or blurred to search (sharpness " + std::to_string(query_sharpness) +
                         ", views " + std::to_string(reference) + ")");
  }
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Mat mask;
  if (!exclude.empty()) {
    mask = cv::Mat(gray.size(), CV_8U, cv::Scalar(255));
    mask.setTo(cv::Scalar(0), exclude);
  }
  timer.Lap(&profile.screen_ms);
  orb_->detectAndCompute(gray, mask, keypoints, descriptors);
  timer.Lap(&profile.detect_ms);
  if (static_cast<int>(keypoints.size()) < options_.min_inliers) {
    ++profile.screened_out;
    return Status::Error("only " + std::to_string(keypoints.size()) + " features in the image");
  }

  // Shortlist: the views most alike in global appearance, the view added last and the keyframe views.
  const cv::Mat thumb = Thumbnail(gray);
  std::vector<std::pair<double, size_t>> ranked;
  size_t newest = 0;
  for (size_t i = 0; i < views_.size(); ++i) {
    ranked.emplace_back(-thumb.dot(views_[i].thumbnail), i);
    if (views_[i].serial > views_[newest].serial) newest = i;
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<size_t> shortlist;
  for (size_t k = 0; k < ranked.size() && static_cast<int>(shortlist.size()) < options_.shortlist; ++k)
    shortlist.push_back(ranked[k].second);
  auto add = [&shortlist](size_t i) {
    if (std::find(shortlist.begin(), shortlist.end(), i) == shortlist.end()) shortlist.push_back(i);
  };
  add(newest);
  for (size_t i = 0; i < views_.size(); ++i)
    if (views_[i].keyframe) add(i);
  timer.Lap(&profile.shortlist_ms);
  return Search(keypoints, descriptors, shortlist, gray, profile);
}

StatusOr<Reacquisition> ViewDatabase::MatchKeyframe(const cv::Mat& gray, int64_t keyframe, const Rigid3& prior,
                                                    const cv::Mat& exclude) {
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height)
    throw std::invalid_argument("ViewDatabase::MatchKeyframe: a grey image of the camera's size is needed");
  ViewSearchProfile profile;
  profile.searches = 1;
  StageTimer timer;
  StatusOr<Reacquisition> found = MatchKeyframeTimed(gray, keyframe, prior, exclude, profile);
  timer.Lap(&profile.total_ms);
  closure_profile_.Add(profile);
  AddToGlobalViewSearchProfile(ViewSearchKind::kLoopClosure, profile);
  return found;
}

StatusOr<Reacquisition> ViewDatabase::MatchKeyframeTimed(const cv::Mat& gray, int64_t keyframe, const Rigid3& prior,
                                                         const cv::Mat& exclude, ViewSearchProfile& profile) {
  std::vector<size_t> keys;
  for (size_t i = 0; i < views_.size(); ++i)
    if (views_[i].keyframe && views_[i].frame == keyframe) keys.push_back(i);
  if (keys.empty()) return Status::Error("no keyframe view of frame " + std::to_string(keyframe));
  StageTimer timer;
  view_.Render(prior);
  cv::Mat mask = view_.FeatureMask();
  if (cv::countNonZero(mask) == 0) return Status::Error("the twin covers no pixel at the tracked pose");
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(31, 31)));
  mask = WithoutExcluded(mask, exclude);
  timer.Lap(&profile.screen_ms);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb_->detectAndCompute(gray, mask, keypoints, descriptors);
  timer.Lap(&profile.detect_ms);
  if (static_cast<int>(keypoints.size()) < options_.closure_min_inliers) {
    ++profile.screened_out;
    return Status::Error("only " + std::to_string(keypoints.size()) + " features on the twin");
  }
  StatusOr<Reacquisition> found = Search(keypoints, descriptors, keys, gray, profile);
  if (!found.ok()) return found;
  if (found->refined < options_.closure_min_inliers)
    return Status::Error(std::to_string(found->refined) + " refined inliers (" +
                         std::to_string(options_.closure_min_inliers) + " needed)");
  if (found->median_px > options_.closure_max_median_px)
    return Status::Error("refined median reprojection " + std::to_string(found->median_px) + " px");
  if (found->refined_spread < options_.closure_min_spread)
    return Status::Error("the refined inliers cover " + std::to_string(static_cast<int>(100 * found->refined_spread)) +
                         "% of the twin");
  return found;
}

}  // namespace twinlabel
