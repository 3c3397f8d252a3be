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
#include <memory>
#include <optional>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/pnp_pose.h"
#include "tracking/template_refiner.h"
#include "tracking/twin_view.h"
#include "tracking/view_search_profile.h"

namespace twinlabel {

struct ViewDatabaseOptions {
  // ORB features per view and per query image; FAST threshold of the detector.
  int orb_features = 800;
  int fast_threshold = 12;
  // Views kept at most; the tracked view farthest in time from a new one goes first (keyframe views stay).
  int max_views = 48;
  // A tracked frame becomes a view when its confidence is at least this and it is this many frames from the
  // nearest stored view.
  double min_view_confidence = 0.75;
  int min_view_spacing = 45;
  // A query whose sharpness (mean absolute Laplacian, see frame_content.h) is below this share of the views'
  // median is not searched: dense smoke or heavy blur, where matching costs time and finds nothing.
  double min_sharpness_ratio = 0.25;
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
  // A verified keyframe view (exact pose) is preferred over a tracked view (which carries the track's drift) that
  // has up to 1 / keyframe_preference times its inliers: once refined, a match against an exact view is more accurate
  // than one against a view that may have drifted, whatever the counts.
  double keyframe_preference = 0.2;
  // The inliers of a found pose are re-aligned with their appearance in the view (the tracker's template search,
  // warped through the twin's surface from the view's pose), and the pose solved again from them: ORB keypoints are
  // only good to a pixel or so, and a pose restarted from them would carry that error into the track.
  bool refine_matches = true;
  // RANSAC of a search on 4-point AP3P samples instead of 5-point EPnP ones (then EPnP on the inliers and LM, as
  // before): each sample costs a fraction and fewer are needed, but the poses found differ, so it is off by default.
  bool ap3p_ransac = false;
  // The RANSAC PnP of a search's views runs on OpenCV's threads (the same results, less wall time where a core is
  // free: a track job with a single keyframe interval runs on one thread).
  bool parallel_views = true;
  TemplateRefineOptions refine = [] {
    TemplateRefineOptions o;
    o.max_shift_px = 3.0;
    o.min_ncc = 0.75;
    return o;
  }();
  // Loop closure (MatchKeyframes) against the keyframe views while tracking: it must refine at least this many
  // inliers to at most this median reprojection error (px of the tracking image), spread over at least this share of
  // the twin's projected extent (a match on a corner of the organ leaves its depth and tilt loose).
  int closure_min_inliers = 60;
  double closure_max_median_px = 0.6;
  double closure_min_spread = 0.4;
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
  bool keyframe_view = false;  // the view matched is a keyframe's (exact pose)
  int refined = 0;             // inliers re-aligned with the view's appearance (0: pose from the keypoints)
  double refined_spread = 0.0; // extent of the refined inliers / extent of the twin's projection (smaller side)
  // Expected error of the refined pose (mm, in the measure of PoseDifferenceMm about the twin's centroid): from the
  // pose covariance of the refined inliers' reprojection errors. 0 when not refined.
  double sigma_mm = 0.0;
  // The query's texture contrast relative to the tracking reference (through the refined inliers and the view's
  // own contrast; see FeatureTemplate::contrast). 1 when not refined.
  double contrast = 1.0;
  // The refined inliers (raw pixels of the query, twin points, the view's appearance): a tracker resumes from them.
  std::vector<TemplatedPoint> points;
};

class ViewDatabase {
 public:
  // `camera` is the camera of the images given (with distortion when they are raw); the twin must outlive it.
  ViewDatabase(const CameraModel& camera, const PatientTwin& twin, const ViewDatabaseOptions& options = {});

  // Whether a tracked frame should become a view (confidence and spacing).
  bool WantsView(int64_t frame, double confidence) const;
  // Adds the view of a grey image at a known pose; `exclude` (optional 0/255 mask of the image's size) marks
  // pixels that must not give features (a burned-in overlay). A view of a frame already held replaces it.
  // Returns false when the twin gave too few features. `contrast`: the image's texture contrast relative to the
  // tracking reference (FrameQuality::contrast), carried by the templates cut from the view.
  bool AddView(const cv::Mat& gray, const Rigid3& cam_from_twin, int64_t frame, bool keyframe,
               const cv::Mat& exclude = cv::Mat(), double contrast = 1.0);
  // Finds the twin in a grey image with no prior pose; fails with the reason when no view gives a verified pose.
  StatusOr<Reacquisition> Reacquire(const cv::Mat& gray, const cv::Mat& exclude = cv::Mat());
  // Loop closure while tracking: matches the image against the keyframe view of `keyframe` only (its pose is
  // exact, so the pose found carries no drift), looking for the twin near `prior` (the tracked pose). Fails unless
  // the pose is verified and refined to the closure limits of the options, or when no keyframe view of that frame
  // is held.
  StatusOr<Reacquisition> MatchKeyframe(const cv::Mat& gray, int64_t keyframe, const Rigid3& prior,
                                        const cv::Mat& exclude = cv::Mat());

  size_t size() const { return views_.size(); }
  const CameraModel& camera() const { return camera_; }
  // Time per stage and counts of this database's searches so far (also added to GlobalViewSearchProfile).
  const ViewSearchProfile& profile(ViewSearchKind kind) const {
    return kind == ViewSearchKind::kReacquire ? reacquire_profile_ : closure_profile_;
  }

 private:
  struct View {
    int64_t frame = 0;
    bool keyframe = false;
    Rigid3 cam_from_twin;
    std::vector<Eigen::Vector3d> points;  // twin points of the descriptors' rows
    cv::Mat descriptors;
    std::vector<Eigen::Vector3d> normals; // twin-frame surface normals at those points
    std::vector<cv::Point2f> pixels;      // where the view saw them (raw tracking-image px)
    std::shared_ptr<const cv::Mat> image; // the view's grey image, for the template refinement
    cv::Mat thumbnail;                    // CV_32F, zero mean, unit norm: global appearance
    double sharpness = 0.0;               // MeasureFrameContent(image).sharpness
    double contrast = 1.0;                // texture contrast relative to the tracking reference
    int64_t serial = 0;                   // order of addition (the newest view is the last one added)
  };
  // One view's correspondences with the query, its verified pose and (refined) figures.
  struct Candidate {
    Reacquisition found;
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> raw;
    std::vector<int> train;  // index into the view's features per correspondence
    std::vector<int> inliers;
  };
  cv::Mat Thumbnail(const cv::Mat& gray) const;
  StatusOr<Reacquisition> Verify(const PnpResult& pnp, const std::vector<Eigen::Vector2d>& raw_pixels,
                                 int matches, ViewSearchProfile& profile);
  // Matches the query's features against `views`, returns the best verified candidate (keyframe views preferred).
  StatusOr<Reacquisition> Search(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                                 const std::vector<size_t>& views, const cv::Mat& gray, ViewSearchProfile& profile);
  // Re-aligns a candidate's inliers with the view's appearance and solves again; false when too few refine.
  bool Refine(const View& view, const cv::Mat& gray, Candidate& candidate, ViewSearchProfile& profile);
  StatusOr<Reacquisition> ReacquireTimed(const cv::Mat& gray, const cv::Mat& exclude, ViewSearchProfile& profile);
  StatusOr<Reacquisition> MatchKeyframeTimed(const cv::Mat& gray, int64_t keyframe, const Rigid3& prior,
                                             const cv::Mat& exclude, ViewSearchProfile& profile);

  CameraModel camera_;
  Eigen::Matrix3d K_;
  const PatientTwin& twin_;
  ViewDatabaseOptions options_;
  TwinView view_;
  cv::Ptr<cv::ORB> orb_;
  std::vector<View> views_;
  int64_t added_ = 0;  // views added so far
  ViewSearchProfile reacquire_profile_, closure_profile_;
  cv::Mat verified_mask_;  // the feature mask at the pose Verify last rendered
};

}  // namespace twinlabel
