#pragma once
// Re-acquisition of the twin after a loss: a database of views whose pose is known (the keyframe a track starts
// from and confidently tracked frames at spaced intervals). Each view holds ORB features detected inside the twin's
// silhouette at its pose, lifted to twin points through the rendered surface. A query image is matched against a
// shortlist of views chosen by global appearance (ratio test), the pose solved by EPnP RANSAC + LM with no prior,
// and verified (inlier count, share and spread, reprojection error, the twin in view) before it is accepted.
// The database lives for one tracking run and is built from that run's keyframes, so a keyframe edited later
// re-tracks its tasks and rebuilds the views: a view is never used with a stale pose.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <optional>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/pnp_pose.h"
#include "tracking/twin_view.h"

namespace twinlabel {

struct ViewDatabaseOptions {
  // ORB features per view and per query image; FAST threshold of the detector.
  int orb_features = 800;
  int fast_threshold = 12;
  // Views kept at most; the oldest tracked view goes first (keyframe views stay).
  int max_views = 48;
  // A tracked frame becomes a view when its confidence is at least this and it is this many frames from the
  // nearest stored view.
  double min_view_confidence = 0.75;
  int min_view_spacing = 45;
  // Views matched per query, best first by the global appearance of the image (plus the newest view).
  int shortlist = 3;
  // Lowe ratio of the best to the second-best descriptor distance.
  double match_ratio = 0.8;
  // Verification: inliers at least this many and this share of the matches, median reprojection error (px of
  // the tracking image) at most this, inliers spread over at least this share of the twin's projected bounding box
  // side, at least this share of the twin's vertices in view.
  int min_inliers = 18;
  double min_inlier_share = 0.2;
  double max_median_px = 1.6;
  double min_spread = 0.25;
  double min_visible_fraction = 0.05;
  PnpOptions pnp = [] {
    PnpOptions o;
    o.ransac_threshold_px = 2.5;
    o.ransac_iterations = 400;
    o.min_inliers = 12;
    return o;
  }();
  TwinViewOptions view;
  bool Check() const;
};

// A pose found by re-acquisition, with its figures.
struct Reacquisition {
  Rigid3 cam_from_twin;
  int64_t view_frame = -1;  // frame of the database view that matched best
  int matches = 0;          // ratio-test matches against that view
  int inliers = 0;
  double median_px = 0.0;   // median reprojection error of the inliers (tracking-image px)
  double spread = 0.0;      // extent of the inliers / extent of the twin's projection (smaller side)
  double visible_fraction = 0.0;
};

class ViewDatabase {
 public:
  // `camera` is the camera of the images given (with distortion when they are raw); the twin must outlive it.
  ViewDatabase(const CameraModel& camera, const PatientTwin& twin, const ViewDatabaseOptions& options = {});

  // Whether a tracked frame should become a view (confidence and spacing).
  bool WantsView(int64_t frame, double confidence) const;
  // Adds the view of a grey image at a known pose; `exclude` (optional 0/255 mask of the image's size) marks
  // pixels that must not give features (a burned-in overlay). Returns false when the twin gave too few features.
  bool AddView(const cv::Mat& gray, const Rigid3& cam_from_twin, int64_t frame, bool keyframe,
               const cv::Mat& exclude = cv::Mat());
  // Finds the twin in a grey image with no prior pose; fails with the reason when no view gives a verified pose.
  StatusOr<Reacquisition> Reacquire(const cv::Mat& gray, const cv::Mat& exclude = cv::Mat());

  size_t size() const { return views_.size(); }
  const CameraModel& camera() const { return camera_; }

 private:
  struct View {
    int64_t frame = 0;
    bool keyframe = false;
    Rigid3 cam_from_twin;
    std::vector<Eigen::Vector3d> points;  // twin points of the descriptors' rows
    cv::Mat descriptors;
    cv::Mat thumbnail;                    // CV_32F, zero mean, unit norm: global appearance
  };
  cv::Mat Thumbnail(const cv::Mat& gray) const;
  StatusOr<Reacquisition> Verify(const PnpResult& pnp, const std::vector<Eigen::Vector2d>& raw_pixels,
                                 int matches);

  CameraModel camera_;
  Eigen::Matrix3d K_;
  const PatientTwin& twin_;
  ViewDatabaseOptions options_;
  TwinView view_;
  cv::Ptr<cv::ORB> orb_;
  std::vector<View> views_;
};

}  // namespace twinlabel
