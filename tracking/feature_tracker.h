#pragma once
// Frame-to-frame rigid tracking of the twin in one video direction: features detected on the rendered twin,
// lifted to twin points, tracked with pyramidal KLT (forward-backward checked), pose by PnP RANSAC seeded by a
// constant-velocity prior and refined by LM. ORB descriptors relocalise the twin after occlusion or loss.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/pnp_pose.h"
#include "tracking/template_refiner.h"
#include "tracking/track_types.h"
#include "tracking/twin_view.h"

namespace twinlabel {

struct FeatureTrackerOptions {
  // Features kept at most. New ones are detected on the rendered twin when fewer than
  // max(min_features, replenish_fraction * the count after the last detection) remain: every re-detection lifts
  // points at an estimated (slightly wrong) pose, so it is done only when needed.
  int max_features = 200;
  int min_features = 40;
  double replenish_fraction = 0.5;
  // Pixels darker than this (8-bit grey), grown by the KLT window, never get features: the black surround of a
  // circular endoscope view has strong corners that do not move with the tissue. 0 = off.
  int min_intensity = 12;
    // goodFeaturesToTrack: minimum distance between features (px), quality level, block size.
  double min_distance_px = 7.0;
  double quality_level = 0.005;
  int block_size = 7;
  // KLT window (px), pyramid levels above the base, and the forward-backward consistency threshold (px).
  int klt_window_px = 21;
  int klt_levels = 3;
  double fb_threshold_px = 0.5;
  // KLT stopping rule per pyramid level: at most this many iterations, or a step below klt_epsilon_px.
  int klt_iterations = 30;
  double klt_epsilon_px = 0.001;
  // Each step first tracks with this many levels (-1: always klt_levels) and redoes the step with klt_levels
  // when fewer than klt_fast_min_fraction of the features pass the forward-backward check.
  int klt_fast_levels = 1;
  double klt_fast_min_fraction = 0.8;
  // Track every feature back into the previous image and drop those not returning within fb_threshold_px. Off:
  // only features without a template are checked so (with refine_templates, the others are compared with their
  // original appearance at the solved pose anyway, a stricter test that also catches occluders).
  bool forward_backward_check = true;
  // New features join the pose estimate after being inliers for this many frames (so that a flood of features
  // on an occluding instrument cannot take over). With fewer than pnp.min_inliers established features the step
  // fails and relocalisation takes over: fresh features alone are never trusted.
  int promote_age = 3;
  // Re-align tracked features with their appearance where they were detected (removes KLT drift), then
  // re-solve the pose. The search starts where the first pose projects the feature's twin point, so a
  // feature that follows something else (an instrument) no longer matches and is dropped.
  bool refine_templates = true;
  TemplateRefineOptions refine;
  // With refine_templates: when KLT keeps fewer than this share of the features (a change of the whole image: haze
  // thickening from frame to frame, an exposure step, a blur burst; KLT has no gain model), the ones it lost are
  // searched again from their projection at the step's pose against their template, which models gain and bias.
  // Features lost one by one (a sliding highlight, an instrument) are not: a highlight that the illumination model
  // half absorbs would bias the point along its path. 0: never.
  double template_rescue_below = 0.7;
  // With refine_templates: the texture contrast of the twin against its appearance at the start (the median gain of
  // the refined features, times the contrast their templates were cut at; haze, a darker exposure and blur lower
  // it). A step below min_contrast is a loss (the organ is hidden in smoke: tracking on there drifts, and a wrong
  // pose is worse than a gap); below good_contrast the confidence falls in proportion.
  double min_contrast = 0.12;
  double good_contrast = 0.3;
  // Re-render at the current pose every this many frames to drop hidden features and replenish.
  int refresh_every = 5;
  // A pose further than this from the constant-velocity prediction (mm at the twin radius) is a failure.
  double max_jump_mm = 25.0;
  // ORB relocalisation after loss: features per image, Lowe ratio, gating radius around the prediction (px).
  bool use_descriptors = true;
  int orb_features = 1000;
  double match_ratio = 0.8;
  double relocalise_radius_px = 80.0;
  // Refresh the descriptor anchor from a confident frame every this many frames (0: keyframe anchor only).
  int anchor_refresh_every = 30;
  // Confidence model: inliers at which the count term saturates, median error (px) at which the error term
  // starts to fall, in-view fraction at which the visibility term saturates.
  int good_inliers = 40;
  double good_reprojection_px = 0.7;
  double good_visible_fraction = 0.5;
  PnpOptions pnp;
  TwinViewOptions view;
  bool Check() const;
};

// The quality figures and confidence of a pose from `features` correspondences of which `inliers` fit with a median
// error of `median_px`, with `visible_fraction` of the twin in view (the tracker's confidence model).
FrameQuality TrackingQuality(int features, int inliers, double median_px, double visible_fraction,
                             const FeatureTrackerOptions& options);

// Tracks one direction. Start at a frame with a known pose, then Step through consecutive frames (any
// direction: the tracker only sees a stream of images).
class FeatureTracker {
 public:
  FeatureTracker(const CameraModel& camera, const PatientTwin& twin, const FeatureTrackerOptions& options = {});

  // Starts at a frame whose cam_from_twin is known (a keyframe). Fails when the twin covers too little of the
  // image to place features.
  // `contrast`: the image's texture contrast relative to the pass's reference when it is not the reference itself
  // (a tracker started at a re-acquired frame in haze; see min_contrast).
  Status Start(const cv::Mat& image, const Rigid3& cam_from_twin, double contrast = 1.0);
  // Tracks into the next image (BGR or grey, the video's size). Fails when tracking is lost; the tracker can
  // then try Relocalise on later images.
  StatusOr<TrackedPose> Step(const cv::Mat& image, int64_t index);
  // The next Step comes this many frames later than the last image (frames without content between them): the
  // motion prediction spans them, and the features are tracked from the last image across the gap.
  void SkipFrames(int frames);
  // After a failure: finds the twin by descriptor matching around the last good pose; on success tracking
  // resumes from this image.
  StatusOr<TrackedPose> Relocalise(const cv::Mat& image, int64_t index);
  // Continues from a pose found by matching this image against a stored view (re-acquisition, loop closure): the
  // matches (raw pixels in this image, twin points, the view's appearance as templates) become the established
  // features, so the next steps are pulled onto the view's appearance and inherit no error of the old features;
  // fresh features are added as usual. The motion model is kept when `keep_motion` (a loop closure while tracking).
  // Fails like Start when too few matches are given. `contrast`: the image's texture contrast relative to the
  // pass's reference, as the match measured it (Reacquisition::contrast).
  [[nodiscard]] Status Resume(const cv::Mat& image, const Rigid3& cam_from_twin,
                              const std::vector<TemplatedPoint>& matches, bool keep_motion, double contrast = 1.0);

  // Pixels (0/255 CV_8U mask of the image's size, or empty) where no feature may be: a burned-in overlay. Features
  // already inside it are dropped.
  void SetExcluded(const cv::Mat& mask);

  const Rigid3& pose() const { return pose_; }
  size_t NumFeatures() const { return features_.size(); }

 private:
  struct Feature {
    cv::Point2f pixel;          // raw video pixel in the last image
    Eigen::Vector3d p_in_twin;  // lifted twin point (mm)
    int age = 0;                // frames survived as an inlier
    std::shared_ptr<const FeatureTemplate> tmpl;  // appearance where detected (null: none)
  };
  struct Anchor {
    std::vector<Eigen::Vector3d> points;
    std::vector<std::shared_ptr<const FeatureTemplate>> templates;
    cv::Mat descriptors;
  };

  cv::Mat ToGray(const cv::Mat& image) const;
  // The twin's feature mask without the image's dark surround (see min_intensity).
  cv::Mat DetectionMask(const cv::Mat& gray) const;
  void BuildPyramid(const cv::Mat& gray, std::vector<cv::Mat>& pyramid) const;
  // KLT of every feature from prev_pyramid_ into `pyramid` with `levels` levels, started at the projection at
  // `predicted`; returns the features passing the forward-backward check, at their new pixels.
  // `survived` (when given) gets 1 per feature of features_ that is among the returned ones.
  std::vector<Feature> TrackFeatures(const std::vector<cv::Mat>& pyramid, const Rigid3& predicted, int levels,
                                     std::vector<char>* survived = nullptr) const;
  void DetectFeatures(const cv::Mat& gray);
  StatusOr<PnpResult> SolveEstablished(const std::vector<Feature>& features, const Rigid3& prior,
                                       std::vector<Eigen::Vector3d>* points,
                                       std::vector<Eigen::Vector2d>* pixels) const;
  void RefreshFeatures(const cv::Mat& gray);
  bool NeedsFeatures() const;
  void MakeAnchor(const cv::Mat& gray, Anchor& anchor);
  FrameQuality Quality(int features, int inliers, double median_px, const Rigid3& pose) const;
  Eigen::Vector2d Undistort(const cv::Point2f& raw) const;
  cv::Point2f ProjectRaw(const Rigid3& pose, const Eigen::Vector3d& p_in_twin) const;

  CameraModel camera_;
  Eigen::Matrix3d K_;
  const PatientTwin& twin_;
  FeatureTrackerOptions options_;
  TwinView view_;
  Eigen::Vector3d pivot_;
  double radius_mm_ = 50.0;
  cv::Ptr<cv::ORB> orb_;

  std::vector<Feature> features_;
  std::vector<cv::Mat> prev_pyramid_;
  std::vector<cv::Mat> next_pyramid_;  // the current image's pyramid, swapped with prev_pyramid_ (buffers reused)
  Rigid3 pose_;
  Rigid3 velocity_;  // cam-frame motion of the last step: pose_t * pose_{t-1}^-1
  int skipped_ = 0;  // frames skipped since the last image (SkipFrames)
  int frames_since_refresh_ = 0;
  size_t detected_count_ = 0;  // features right after the last detection
  double contrast_ = 1.0;      // the last step's texture contrast relative to the start (see min_contrast)
  int frames_since_anchor_ = 0;
  cv::Mat excluded_;  // see SetExcluded
  Anchor key_anchor_;
  Anchor recent_anchor_;
  bool started_ = false;
};

}  // namespace twinlabel
