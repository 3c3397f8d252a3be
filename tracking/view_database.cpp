#include "tracking/view_database.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace twinlabel {
namespace {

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

}  // namespace

bool ViewDatabaseOptions::Check() const {
  return orb_features > 0 && fast_threshold > 0 && max_views >= 1 && min_view_confidence >= 0 &&
         min_view_confidence <= 1 && min_view_spacing >= 1 && shortlist >= 1 && match_ratio > 0 && match_ratio <= 1 &&
         min_inliers >= 4 && min_inlier_share >= 0 && min_inlier_share <= 1 && max_median_px > 0 && min_spread >= 0 &&
         min_visible_fraction >= 0 && pnp.Check() && view.Check();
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
                           const cv::Mat& exclude) {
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
    if (auto p = view_.Lift(keypoints[i].pt)) {
      v.points.push_back(*p);
      v.descriptors.push_back(descriptors.row(static_cast<int>(i)));
    }
  }
  if (static_cast<int>(v.points.size()) < options_.min_inliers) return false;
  v.thumbnail = Thumbnail(gray);
  if (static_cast<int>(views_.size()) >= options_.max_views) {
    auto oldest = views_.end();
    for (auto it = views_.begin(); it != views_.end(); ++it)
      if (!it->keyframe && (oldest == views_.end() || it->frame < oldest->frame)) oldest = it;
    if (oldest == views_.end()) return false;  // only keyframe views: keep them
    views_.erase(oldest);
  }
  views_.push_back(std::move(v));
  return true;
}

StatusOr<Reacquisition> ViewDatabase::Verify(const PnpResult& pnp, const std::vector<Eigen::Vector2d>& raw_pixels,
                                             int matches) {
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
  view_.Render(pnp.cam_from_twin);
  const cv::Rect silhouette = cv::boundingRect(view_.FeatureMask());
  if (silhouette.area() <= 0) return Status::Error("the twin covers no pixel at the pose");
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  int inside = 0;
  const cv::Mat mask = view_.FeatureMask();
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

StatusOr<Reacquisition> ViewDatabase::Reacquire(const cv::Mat& gray, const cv::Mat& exclude) {
  if (views_.empty()) return Status::Error("no views to re-acquire from");
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height)
    throw std::invalid_argument("ViewDatabase::Reacquire: a grey image of the camera's size is needed");
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Mat mask;
  if (!exclude.empty()) {
    mask = cv::Mat(gray.size(), CV_8U, cv::Scalar(255));
    mask.setTo(cv::Scalar(0), exclude);
  }
  orb_->detectAndCompute(gray, mask, keypoints, descriptors);
  if (static_cast<int>(keypoints.size()) < options_.min_inliers)
    return Status::Error("only " + std::to_string(keypoints.size()) + " features in the image");

  // Shortlist: the views most alike in global appearance, and the newest view.
  const cv::Mat thumb = Thumbnail(gray);
  std::vector<std::pair<double, size_t>> ranked;
  size_t newest = 0;
  for (size_t i = 0; i < views_.size(); ++i) {
    ranked.emplace_back(-thumb.dot(views_[i].thumbnail), i);
    if (views_[i].frame > views_[newest].frame) newest = i;
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<size_t> shortlist;
  for (size_t k = 0; k < ranked.size() && static_cast<int>(shortlist.size()) < options_.shortlist; ++k)
    shortlist.push_back(ranked[k].second);
  if (std::find(shortlist.begin(), shortlist.end(), newest) == shortlist.end()) shortlist.push_back(newest);

  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::string why = "no view matched";
  std::optional<Reacquisition> best;
  for (size_t vi : shortlist) {
    const View& v = views_[vi];
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(descriptors, v.descriptors, knn, 2);
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> pixels, raw;
    for (const auto& m : knn) {
      if (m.empty()) continue;
      if (m.size() == 2 && m[0].distance > options_.match_ratio * m[1].distance) continue;
      const cv::Point2f& kp = keypoints[static_cast<size_t>(m[0].queryIdx)].pt;
      const Eigen::Vector2d r(kp.x, kp.y);
      points.push_back(v.points[static_cast<size_t>(m[0].trainIdx)]);
      raw.push_back(r);
      pixels.push_back(camera_.HasDistortion() ? camera_.UndistortPixel(r) : r);
    }
    const int matches = static_cast<int>(points.size());
    if (matches < options_.min_inliers) {
      why = "view of frame " + std::to_string(v.frame) + ": " + std::to_string(matches) + " matches";
      continue;
    }
    StatusOr<PnpResult> pnp = SolvePnpPoseWithoutPrior(points, pixels, K_, options_.pnp);
    if (!pnp.ok()) {
      why = "view of frame " + std::to_string(v.frame) + ": " + pnp.status().message();
      continue;
    }
    StatusOr<Reacquisition> verified = Verify(*pnp, raw, matches);
    if (!verified.ok()) {
      why = "view of frame " + std::to_string(v.frame) + ": " + verified.status().message();
      continue;
    }
    Reacquisition r = *verified;
    r.view_frame = v.frame;
    if (!best || r.inliers > best->inliers) best = r;
  }
  if (!best) return Status::Error("re-acquisition failed (" + why + ")");
  return *best;
}

}  // namespace twinlabel
