#include "tracking/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>
#include <string>

#include "core/log.h"
#include "tracking/track_fusion.h"

namespace twinlabel {

bool FeatureTrackerOptions::Check() const {
  return max_features > 0 && min_features >= 0 && min_features <= max_features && min_intensity >= 0 &&
         min_intensity < 255 && replenish_fraction >= 0 && replenish_fraction <= 1 && min_distance_px > 0 &&
         quality_level > 0 && block_size >= 3 && klt_window_px >= 5 && klt_levels >= 0 && fb_threshold_px > 0 &&
         klt_iterations >= 1 && klt_epsilon_px > 0 && klt_fast_levels >= -1 && klt_fast_min_fraction >= 0 &&
         klt_fast_min_fraction <= 1 && template_rescue_below >= 0 && template_rescue_below <= 1 && min_contrast >= 0 &&
         good_contrast > 0 && refresh_every >= 1 && max_jump_mm > 0 && orb_features > 0 &&
         match_ratio > 0 && match_ratio <= 1 && relocalise_radius_px > 0 && promote_age >= 0 &&
         anchor_refresh_every >= 0 && good_inliers > 0 && good_reprojection_px > 0 && good_visible_fraction > 0 &&
         pnp.Check() && refine.Check() && view.Check();
}

namespace {

// The image's texture contrast from the refined features (template contrast, image contrast): the median over the
// features cut from the clearest references (the better half, at least 10), so that templates cut in haze, whose
// gain is the least certain, weigh only when nothing clearer is tracked.
double ImageContrast(std::vector<std::pair<double, double>> contrasts) {
  std::sort(contrasts.begin(), contrasts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  const size_t n = std::min(contrasts.size(), std::max<size_t>(10, contrasts.size() / 2));
  std::vector<double> values;
  for (size_t i = 0; i < n; ++i) values.push_back(contrasts[i].second);
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

}  // namespace

FeatureTracker::FeatureTracker(const CameraModel& camera, const PatientTwin& twin,
                               const FeatureTrackerOptions& options)
    : camera_(camera), K_(camera.K()), twin_(twin), options_(options), view_(camera, twin, options.view) {
  if (!options_.Check()) throw std::invalid_argument("FeatureTracker: invalid FeatureTrackerOptions");
  pivot_ = twin.Centroid();
  radius_mm_ = std::max(1.0, 0.5 * twin.Bounds().Diagonal());
  if (options_.use_descriptors) orb_ = cv::ORB::create(options_.orb_features);
}

cv::Mat FeatureTracker::ToGray(const cv::Mat& image) const {
  if (image.cols != camera_.width || image.rows != camera_.height) {
    throw std::invalid_argument("FeatureTracker: image size " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " differs from the camera's");
  }
  if (image.type() == CV_8UC1) return image;
  cv::Mat gray;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  } else {
    throw std::invalid_argument("FeatureTracker: images must be 8-bit grey, BGR or BGRA");
  }
  return gray;
}

void FeatureTracker::BuildPyramid(const cv::Mat& gray, std::vector<cv::Mat>& pyramid) const {
  cv::buildOpticalFlowPyramid(gray, pyramid, cv::Size(options_.klt_window_px, options_.klt_window_px),
                              options_.klt_levels, true);
}

Eigen::Vector2d FeatureTracker::Undistort(const cv::Point2f& raw) const {
  const Eigen::Vector2d p(raw.x, raw.y);
  return camera_.HasDistortion() ? camera_.UndistortPixel(p) : p;
}

cv::Point2f FeatureTracker::ProjectRaw(const Rigid3& pose, const Eigen::Vector3d& p_in_twin) const {
  const Eigen::Vector2d px = camera_.Project(pose * p_in_twin);
  return cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
}

void FeatureTracker::SetExcluded(const cv::Mat& mask) {
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.cols != camera_.width || mask.rows != camera_.height))
    throw std::invalid_argument("FeatureTracker::SetExcluded: a mask of the image's size is needed");
  excluded_ = mask;
  if (mask.empty()) return;
  std::vector<Feature> kept;
  for (const Feature& f : features_) {
    const int x = std::clamp(static_cast<int>(std::lround(f.pixel.x)), 0, mask.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(f.pixel.y)), 0, mask.rows - 1);
    if (!mask.at<uint8_t>(y, x)) kept.push_back(f);
  }
  features_ = std::move(kept);
}

cv::Mat FeatureTracker::DetectionMask(const cv::Mat& gray) const {
  cv::Mat mask = view_.FeatureMask();
  if (!excluded_.empty()) mask.setTo(cv::Scalar(0), excluded_);
  if (options_.min_intensity <= 0) return mask;
  cv::Mat dark;
  cv::threshold(gray, dark, options_.min_intensity - 1, 255, cv::THRESH_BINARY_INV);
  if (cv::countNonZero(dark) == 0) return mask;
  const int grow = options_.klt_window_px | 1;
  cv::dilate(dark, dark, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(grow, grow)));
  mask.setTo(cv::Scalar(0), dark);
  return mask;
}

void FeatureTracker::DetectFeatures(const cv::Mat& gray) {
  const int wanted = options_.max_features - static_cast<int>(features_.size());
  if (wanted <= 0) return;
  cv::Mat mask = DetectionMask(gray);
  const int radius = static_cast<int>(std::ceil(options_.min_distance_px));
  for (const Feature& f : features_) cv::circle(mask, f.pixel, radius, cv::Scalar(0), -1);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(gray, corners, wanted, options_.quality_level, options_.min_distance_px, mask,
                          options_.block_size);
  if (corners.empty()) return;
  cv::cornerSubPix(gray, corners, cv::Size(3, 3), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 20, 0.01));
  auto image = std::make_shared<const cv::Mat>(gray.clone());
  for (const cv::Point2f& c : corners) {
    auto s = view_.LiftSurface(c);
    if (!s) continue;
    std::shared_ptr<const FeatureTemplate> tmpl;
    if (options_.refine_templates) {
      auto t = std::make_shared<FeatureTemplate>();
      t->image = image;
      t->pixel = Eigen::Vector2d(c.x, c.y);
      t->normal_in_twin = s->normal_in_twin;
      t->cam_from_twin = pose_;
      t->contrast = contrast_;
      tmpl = t;
    }
    features_.push_back({c, s->p_in_twin, 0, tmpl});
  }
  detected_count_ = features_.size();
}

bool FeatureTracker::NeedsFeatures() const {
  const double wanted = std::max<double>(options_.min_features, options_.replenish_fraction * detected_count_);
  return static_cast<double>(features_.size()) < wanted;
}

void FeatureTracker::RefreshFeatures(const cv::Mat& gray) {
  view_.Render(pose_);
  std::vector<Feature> kept;
  kept.reserve(features_.size());
  for (const Feature& f : features_) {
    if (view_.Visible(f.p_in_twin)) kept.push_back(f);
  }
  features_ = std::move(kept);
  if (NeedsFeatures()) DetectFeatures(gray);
  frames_since_refresh_ = 0;
}

void FeatureTracker::MakeAnchor(const cv::Mat& gray, Anchor& anchor) {
  anchor = Anchor();
  if (!orb_) return;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb_->detectAndCompute(gray, DetectionMask(gray), keypoints, descriptors);
  auto image = std::make_shared<const cv::Mat>(gray.clone());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    if (auto s = view_.LiftSurface(keypoints[i].pt)) {
      anchor.points.push_back(s->p_in_twin);
      auto t = std::make_shared<FeatureTemplate>();
      t->image = image;
      t->pixel = Eigen::Vector2d(keypoints[i].pt.x, keypoints[i].pt.y);
      t->normal_in_twin = s->normal_in_twin;
      t->cam_from_twin = view_.pose();
      t->contrast = contrast_;
      anchor.templates.push_back(t);
      anchor.descriptors.push_back(descriptors.row(static_cast<int>(i)));
    }
  }
}

FrameQuality TrackingQuality(int features, int inliers, double median_px, double visible_fraction,
                             const FeatureTrackerOptions& options) {
  FrameQuality q;
  q.features = features;
  q.inliers = inliers;
  q.inlier_ratio = features > 0 ? static_cast<double>(q.inliers) / features : 0.0;
  q.median_reprojection_px = median_px;
  q.visible_fraction = visible_fraction;
  const double c_count = std::min(1.0, static_cast<double>(q.inliers) / options.good_inliers);
  const double c_ratio = std::min(1.0, q.inlier_ratio / 0.7);
  const double c_error = std::min(1.0, options.good_reprojection_px / std::max(q.median_reprojection_px, 1e-9));
  const double c_visible = std::min(1.0, q.visible_fraction / options.good_visible_fraction);
  q.confidence = std::clamp(c_count * c_ratio * c_error * c_visible, 0.0, 1.0);
  return q;
}

FrameQuality FeatureTracker::Quality(int features, int inliers, double median_px, const Rigid3& pose) const {
  return TrackingQuality(features, inliers, median_px, view_.InViewFraction(pose), options_);
}

Status FeatureTracker::Start(const cv::Mat& image, const Rigid3& cam_from_twin, double contrast) {
  const cv::Mat gray = ToGray(image);
  pose_ = cam_from_twin;
  velocity_ = Rigid3::Identity();
  contrast_ = contrast;
  features_.clear();
  view_.Render(pose_);
  if (view_.CoveredPixels() < 100.0) {
    return Status::Error("the twin covers almost none of the image at the start pose (" +
                         std::to_string(static_cast<int>(view_.CoveredPixels())) + " px); check the keyframe pose");
  }
  DetectFeatures(gray);
  if (static_cast<int>(features_.size()) < options_.pnp.min_inliers) {
    return Status::Error("found only " + std::to_string(features_.size()) +
                         " trackable features on the twin at the start pose (texture too weak or twin too small)");
  }
  for (Feature& f : features_) f.age = options_.promote_age;  // lifted at the exact keyframe pose
  BuildPyramid(gray, prev_pyramid_);
  MakeAnchor(gray, key_anchor_);
  recent_anchor_ = Anchor();
  frames_since_refresh_ = 0;
  frames_since_anchor_ = 0;
  started_ = true;
  return Status::Ok();
}

Status FeatureTracker::Resume(const cv::Mat& image, const Rigid3& cam_from_twin,
                              const std::vector<TemplatedPoint>& matches, bool keep_motion, double contrast) {
  if (static_cast<int>(matches.size()) < options_.pnp.min_inliers)
    return Status::Error("only " + std::to_string(matches.size()) + " view matches to resume from");
  const cv::Mat gray = ToGray(image);
  if (!keep_motion) velocity_ = Rigid3::Identity();
  pose_ = cam_from_twin;
  contrast_ = contrast;
  features_.clear();
  for (const TemplatedPoint& m : matches)
    features_.push_back({m.pixel, m.p_in_twin, options_.promote_age, options_.refine_templates ? m.tmpl : nullptr});
  if (!excluded_.empty()) SetExcluded(excluded_);
  BuildPyramid(gray, prev_pyramid_);
  detected_count_ = features_.size();
  RefreshFeatures(gray);
  if (!started_) {
    MakeAnchor(gray, key_anchor_);
    started_ = true;
  }
  recent_anchor_ = Anchor();
  frames_since_anchor_ = 0;
  return Status::Ok();
}

StatusOr<PnpResult> FeatureTracker::SolveEstablished(const std::vector<Feature>& features, const Rigid3& prior,
                                                     std::vector<Eigen::Vector3d>* points,
                                                     std::vector<Eigen::Vector2d>* pixels) const {
  points->clear();
  pixels->clear();
  std::vector<Eigen::Vector3d> solver_points;
  std::vector<Eigen::Vector2d> solver_pixels;
  int established = 0;
  for (const Feature& f : features) {
    points->push_back(f.p_in_twin);
    pixels->push_back(Undistort(f.pixel));
    if (f.age >= options_.promote_age) ++established;
  }
  // Too few established features: the fresh ones alone may sit on an occluder that moves coherently (an
  // instrument), and a pose fitted to them follows it with a small reprojection error. Report the loss instead;
  // descriptor relocalisation against the anchors (verified appearance of the twin) takes over.
  if (established < options_.pnp.min_inliers) {
    return Status::Error("only " + std::to_string(established) + " established features left");
  }
  for (size_t i = 0; i < features.size(); ++i) {
    if (features[i].age < options_.promote_age) continue;
    solver_points.push_back((*points)[i]);
    solver_pixels.push_back((*pixels)[i]);
  }
  return SolvePnpPose(solver_points, solver_pixels, K_, prior, options_.pnp);
}

std::vector<FeatureTracker::Feature> FeatureTracker::TrackFeatures(const std::vector<cv::Mat>& pyramid,
                                                                   const Rigid3& predicted, int levels,
                                                                   std::vector<char>* survived) const {
  std::vector<Feature> tracked;
  if (survived) survived->assign(features_.size(), 0);
  if (features_.empty()) return tracked;
  std::vector<cv::Point2f> prev_pts, next_pts;
  prev_pts.reserve(features_.size());
  next_pts.reserve(features_.size());
  for (const Feature& f : features_) {
    prev_pts.push_back(f.pixel);
    next_pts.push_back(ProjectRaw(predicted, f.p_in_twin));
  }
  const cv::Size win(options_.klt_window_px, options_.klt_window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, options_.klt_iterations,
                                  options_.klt_epsilon_px);
  std::vector<uchar> status;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid, prev_pts, next_pts, status, err, win, levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // The backward pass checks the features that no template will check later (all of them when asked to).
  const bool templates_check = options_.refine_templates && !options_.forward_backward_check;
  std::vector<size_t> checked;
  std::vector<cv::Point2f> from, back;
  for (size_t i = 0; i < prev_pts.size(); ++i) {
    if (!status[i] || (templates_check && features_[i].tmpl)) continue;
    checked.push_back(i);
    from.push_back(next_pts[i]);
    back.push_back(prev_pts[i]);
  }
  std::vector<uchar> back_status;
  if (!from.empty()) {
    cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid_, from, back, back_status, err, win, levels, criteria,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
  }
  std::vector<uchar> passed(prev_pts.size(), 0);
  for (size_t i = 0; i < prev_pts.size(); ++i) passed[i] = status[i] && templates_check && features_[i].tmpl;
  for (size_t j = 0; j < checked.size(); ++j) {
    const cv::Point2f d = back[j] - prev_pts[checked[j]];
    passed[checked[j]] = back_status[j] && d.x * d.x + d.y * d.y <= options_.fb_threshold_px * options_.fb_threshold_px;
  }
  const float w = static_cast<float>(camera_.width), h = static_cast<float>(camera_.height);
  for (size_t i = 0; i < prev_pts.size(); ++i) {
    if (!passed[i]) continue;
    const cv::Point2f& p = next_pts[i];
    if (p.x < 0 || p.y < 0 || p.x > w - 1 || p.y > h - 1) continue;
    tracked.push_back({p, features_[i].p_in_twin, features_[i].age, features_[i].tmpl});
    if (survived) (*survived)[i] = 1;
  }
  return tracked;
}

StatusOr<TrackedPose> FeatureTracker::Step(const cv::Mat& image, int64_t index) {
  if (!started_) throw std::logic_error("FeatureTracker::Step before Start");
  const cv::Mat gray = ToGray(image);
  // The previous step's buffers are rebuilt in place: a fresh pyramid per frame (about 9 MB at 1280x1024 with
  // derivatives) cost more in page faults than in arithmetic.
  std::vector<cv::Mat>& pyramid = next_pyramid_;
  BuildPyramid(gray, pyramid);
  // After skipped frames (SkipFrames) the motion model spans them too.
  const double span = 1.0 + skipped_;
  const Rigid3 predicted = skipped_ > 0 ? InterpolateScrew(Rigid3::Identity(), velocity_, span) * pose_
                                        : velocity_ * pose_;
  skipped_ = 0;

  // Most steps need only the finest levels: the constant-velocity prediction starts each feature within a pixel or
  // two. When too many features fail there, the step is redone with the whole pyramid (fast motion, a jerk).
  std::vector<Feature> tracked;
  std::vector<char> survived;
  if (options_.klt_fast_levels >= 0 && options_.klt_fast_levels < options_.klt_levels) {
    tracked = TrackFeatures(pyramid, predicted, options_.klt_fast_levels, &survived);
    if (static_cast<double>(tracked.size()) < options_.klt_fast_min_fraction * static_cast<double>(features_.size())) {
      tracked = TrackFeatures(pyramid, predicted, options_.klt_levels, &survived);
    }
  } else {
    tracked = TrackFeatures(pyramid, predicted, options_.klt_levels, &survived);
  }
  const size_t klt_kept = tracked.size();
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  StatusOr<PnpResult> pnp = SolveEstablished(tracked, predicted, &points, &pixels);
  size_t rescued = 0;
  std::vector<std::pair<double, double>> contrasts;  // per refined feature: its template's contrast, the image's
  if (options_.refine_templates) {
    // Pull each feature back onto its original appearance, then solve again from the first pose (or, when KLT
    // kept too few for one, from the motion prediction).
    const Rigid3 search_pose = pnp.ok() ? pnp->cam_from_twin : predicted;
    std::vector<Feature> verified;
    verified.reserve(features_.size());
    const auto refine = [&](Feature f) {
      const cv::Point2f projected = ProjectRaw(search_pose, f.p_in_twin);
      double relative = 0;
      const auto x = RefineAgainstTemplate(gray, Eigen::Vector2d(projected.x, projected.y), *f.tmpl, f.p_in_twin,
                                           search_pose, camera_, options_.refine, &relative);
      if (!x) return false;
      f.pixel = cv::Point2f(static_cast<float>(x->x()), static_cast<float>(x->y()));
      verified.push_back(f);
      contrasts.push_back({f.tmpl->contrast, relative * f.tmpl->contrast});
      return true;
    };
    if (pnp.ok()) {
      for (Feature& f : tracked) {
        if (!f.tmpl) verified.push_back(f);
        else refine(f);
      }
    }
    // KLT compares consecutive images without a gain model (see template_rescue_below).
    if (options_.template_rescue_below > 0 &&
        (!pnp.ok() || static_cast<double>(klt_kept) < options_.template_rescue_below * features_.size())) {
      for (size_t i = 0; i < features_.size(); ++i) {
        const bool retry = !pnp.ok() || !survived[i];
        if (retry && features_[i].tmpl && refine(features_[i])) ++rescued;
      }
    }
    if (pnp.ok() || rescued > 0) {
      tracked = std::move(verified);
      pnp = SolveEstablished(tracked, search_pose, &points, &pixels);
    }
  }
  const double contrast = contrasts.empty() ? contrast_ : ImageContrast(contrasts);
  if (Log().should_log(spdlog::level::trace))
    Log().trace("tracker frame {}: {} features, {} through KLT, {} after template refinement ({} rescued), "
                "contrast {:.3f}", index, features_.size(), klt_kept, tracked.size(), rescued, contrast);
  if (pnp.ok() && options_.refine_templates && contrast < options_.min_contrast) {
    std::swap(prev_pyramid_, pyramid);
    features_.clear();
    return Status::Error("frame " + std::to_string(index) + ": too hazy to track (texture contrast " +
                         std::to_string(contrast) + " of the reference's)");
  }
  if (!pnp.ok()) {
    std::swap(prev_pyramid_, pyramid);
    features_.clear();
    return Status::Error("frame " + std::to_string(index) + ": tracking lost (" + pnp.status().message() + ")");
  }
  const double jump = PoseDifferenceMm(pnp->cam_from_twin, predicted, pivot_, radius_mm_);
  if (jump > options_.max_jump_mm) {
    std::swap(prev_pyramid_, pyramid);
    features_.clear();
    return Status::Error("frame " + std::to_string(index) + ": pose jumped " + std::to_string(jump) +
                         " mm from the motion prediction");
  }
  // Every tracked feature, established or new, is judged at the final pose.
  const std::vector<double> errors = ReprojectionErrors(points, pixels, K_, pnp->cam_from_twin);
  std::vector<Feature> inliers;
  std::vector<double> inlier_errors;
  for (size_t i = 0; i < tracked.size(); ++i) {
    if (!(errors[i] < options_.pnp.ransac_threshold_px)) continue;
    inliers.push_back(tracked[i]);
    ++inliers.back().age;
    inlier_errors.push_back(errors[i]);
  }
  double median = 0.0;
  if (!inlier_errors.empty()) {
    std::nth_element(inlier_errors.begin(), inlier_errors.begin() + inlier_errors.size() / 2, inlier_errors.end());
    median = inlier_errors[inlier_errors.size() / 2];
  }
  TrackedPose out;
  out.index = index;
  out.cam_from_twin = pnp->cam_from_twin;
  out.quality = Quality(static_cast<int>(features_.size()), static_cast<int>(inliers.size()), median,
                        pnp->cam_from_twin);
  out.quality.contrast = contrast;
  if (options_.refine_templates)
    out.quality.confidence *= std::clamp(contrast / options_.good_contrast, 0.0, 1.0);
  contrast_ = contrast;
  features_ = std::move(inliers);
  velocity_ = pnp->cam_from_twin * pose_.Inverse();
  if (span > 1.0) velocity_ = InterpolateScrew(Rigid3::Identity(), velocity_, 1.0 / span);  // per frame again
  pose_ = pnp->cam_from_twin;
  std::swap(prev_pyramid_, pyramid);
  ++frames_since_refresh_;
  ++frames_since_anchor_;
  if (frames_since_refresh_ >= options_.refresh_every || NeedsFeatures()) {
    RefreshFeatures(gray);
  }
  if (orb_ && options_.anchor_refresh_every > 0 && frames_since_anchor_ >= options_.anchor_refresh_every &&
      out.quality.confidence > 0.8) {
    if (frames_since_refresh_ != 0) view_.Render(pose_);
    MakeAnchor(gray, recent_anchor_);
    frames_since_anchor_ = 0;
  }
  return out;
}

void FeatureTracker::SkipFrames(int frames) { skipped_ += std::max(0, frames); }

StatusOr<TrackedPose> FeatureTracker::Relocalise(const cv::Mat& image, int64_t index) {
  if (!started_) throw std::logic_error("FeatureTracker::Relocalise before Start");
  if (!orb_) return Status::Error("frame " + std::to_string(index) + ": relocalisation needs descriptors");
  const cv::Mat gray = ToGray(image);
  const Rigid3 prior = pose_;
  view_.Render(prior);
  cv::Mat mask = view_.FeatureMask();
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(41, 41)));
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb_->detectAndCompute(gray, mask, keypoints, descriptors);
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<cv::Point2f> raw;
  std::vector<std::shared_ptr<const FeatureTemplate>> templates;
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  const double r2 = options_.relocalise_radius_px * options_.relocalise_radius_px;
  for (const Anchor* anchor : {&key_anchor_, &recent_anchor_}) {
    if (anchor->descriptors.empty() || descriptors.empty()) continue;
    std::vector<std::vector<cv::DMatch>> matches;
    matcher.knnMatch(descriptors, anchor->descriptors, matches, 2);
    for (const auto& m : matches) {
      if (m.empty()) continue;
      if (m.size() == 2 && m[0].distance > options_.match_ratio * m[1].distance) continue;
      const cv::Point2f& kp = keypoints[static_cast<size_t>(m[0].queryIdx)].pt;
      const Eigen::Vector3d& p = anchor->points[static_cast<size_t>(m[0].trainIdx)];
      const cv::Point2f predicted = ProjectRaw(prior, p);
      const cv::Point2f d = predicted - kp;
      if (d.x * d.x + d.y * d.y > r2) continue;
      points.push_back(p);
      pixels.push_back(Undistort(kp));
      raw.push_back(kp);
      templates.push_back(options_.refine_templates ? anchor->templates[static_cast<size_t>(m[0].trainIdx)] : nullptr);
    }
  }
  PnpOptions pnp_options = options_.pnp;
  pnp_options.prior_inlier_fraction_to_skip_ransac = 0.0;
  pnp_options.ransac_iterations = std::max(pnp_options.ransac_iterations, 500);
  StatusOr<PnpResult> pnp = SolvePnpPose(points, pixels, K_, prior, pnp_options);
  if (!pnp.ok()) {
    return Status::Error("frame " + std::to_string(index) + ": relocalisation failed (" + pnp.status().message() +
                         ")");
  }
  TrackedPose out;
  out.index = index;
  out.cam_from_twin = pnp->cam_from_twin;
  out.quality = Quality(static_cast<int>(points.size()), static_cast<int>(pnp->inliers.size()),
                        pnp->median_reprojection_px, pnp->cam_from_twin);
  out.quality.relocalised = true;
  features_.clear();
  for (int i : pnp->inliers) {
    features_.push_back({raw[static_cast<size_t>(i)], points[static_cast<size_t>(i)], options_.promote_age,
                         templates[static_cast<size_t>(i)]});
  }
  pose_ = pnp->cam_from_twin;
  velocity_ = Rigid3::Identity();
  BuildPyramid(gray, prev_pyramid_);
  RefreshFeatures(gray);
  return out;
}

}  // namespace twinlabel
