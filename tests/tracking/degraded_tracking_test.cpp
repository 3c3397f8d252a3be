// Tracking through changes of the whole image that KLT (no gain model) cannot follow: features KLT drops are found
// again by their gain/bias-compensated templates, an exposure step leaves the measured texture contrast alone, a
// thickening haze lowers it until the tracker declares the frame too hazy (a gap, not a drifting pose), a loss
// followed by a re-acquisition is tracked back from the re-acquired frame, a short black insert is crossed by the
// tracker itself, and fusion spreads an arrival residual only since the last restart.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <vector>

#include "tests/tracking/tracking_scene.h"
#include "tracking/feature_tracker.h"
#include "tracking/pose_propagation.h"
#include "tracking/track_fusion.h"

namespace twinlabel {
namespace {

using testing::MakeTrackingScene;
using testing::TrackingScene;
using testing::TrackingSceneOptions;
using testing::VertexError;

TrackingScene Scene(int frames) {
  TrackingSceneOptions o;
  o.frames = frames;
  o.seed = 5;
  return MakeTrackingScene(o);
}

// The frame seen through a grey-white haze of opacity `alpha`, with sensor noise.
cv::Mat Hazed(const cv::Mat& grey, double alpha, uint64_t seed) {
  cv::Mat f, noise(grey.size(), CV_32F);
  grey.convertTo(f, CV_32F);
  f = (1.0 - alpha) * f + alpha * 205.0;
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.2);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

TEST(DegradedTracking, AnExposureStepLeavesTheMeasuredContrastAlone) {
  const TrackingScene scene = Scene(41);
  FeatureTracker tracker(scene.camera, scene.twin);
  ASSERT_TRUE(tracker.Start(scene.frames[0], scene.gt[0]).ok());
  for (size_t i = 1; i < scene.frames.size(); ++i) {
    const cv::Mat frame = Hazed(scene.frames[i] * (i < 20 ? 1.0 : 0.55), 0.0, i);  // the exposure step at 20
    StatusOr<TrackedPose> p = tracker.Step(frame, static_cast<int64_t>(i));
    ASSERT_TRUE(p.ok()) << "frame " << i << ": " << p.status().message();
    EXPECT_LT(VertexError(scene.twin, p->cam_from_twin, scene.gt[i])[0], 0.5) << "frame " << i;
    // The texture scales with the brightness: the contrast relative to it stays the reference's.
    EXPECT_NEAR(p->quality.contrast, 1.0, 0.2) << "frame " << i;
  }
}

TEST(DegradedTracking, FeaturesThatKltDropsAreFoundAgainByTheirTemplates) {
  const TrackingScene scene = Scene(41);
  // A steady haze (opacity 0.75) under a 5 % flicker, compressed: the faint texture left is blocky and moves by
  // several grey levels from frame to frame. KLT (no gain model) keeps almost none of the features; their
  // templates, cut in the same haze and compensated for gain and bias, still find them.
  auto frame = [&](size_t i) {
    cv::Mat hazed = Hazed(scene.frames[i], 0.75, i) * (i % 2 == 0 ? 1.0 : 1.05);
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", hazed, jpeg, {cv::IMWRITE_JPEG_QUALITY, 30});
    return cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  };
  auto run = [&](double rescue_below, double* worst_mm) {
    FeatureTrackerOptions o;
    o.template_rescue_below = rescue_below;
    FeatureTracker tracker(scene.camera, scene.twin, o);
    if (!tracker.Start(frame(0), scene.gt[0]).ok()) return -2;
    *worst_mm = 0;
    for (size_t i = 1; i < scene.frames.size(); ++i) {
      StatusOr<TrackedPose> p = tracker.Step(frame(i), static_cast<int64_t>(i));
      if (!p.ok()) return static_cast<int>(i);
      *worst_mm = std::max(*worst_mm, VertexError(scene.twin, p->cam_from_twin, scene.gt[i])[0]);
    }
    return -1;
  };
  double worst = 0, worst_plain = 0;
  EXPECT_EQ(run(0.7, &worst), -1) << "lost with the rescue";
  EXPECT_LT(worst, 1.0);
  EXPECT_GT(run(0.0, &worst_plain), 0) << "without the rescue the twin should be lost";
}

TEST(DegradedTracking, ContrastFallsWithTheHazeAndDenseHazeIsALossNotADriftingPose) {
  const TrackingScene scene = Scene(60);
  FeatureTracker tracker(scene.camera, scene.twin);
  ASSERT_TRUE(tracker.Start(scene.frames[0], scene.gt[0]).ok());
  std::vector<double> contrast;
  int lost_at = -1;
  double lost_alpha = 0;
  std::string why;
  for (size_t i = 1; i < scene.frames.size(); ++i) {
    const double alpha = i < 10 ? 0.0 : std::min(0.99, 0.03 * (i - 9));  // thickens by 3 % a frame
    StatusOr<TrackedPose> p = tracker.Step(Hazed(scene.frames[i], alpha, i), static_cast<int64_t>(i));
    if (!p.ok()) {
      lost_at = static_cast<int>(i);
      lost_alpha = alpha;
      why = p.status().message();
      break;
    }
    contrast.push_back(p->quality.contrast);
    EXPECT_LT(VertexError(scene.twin, p->cam_from_twin, scene.gt[i])[0], 1.0) << "frame " << i << " alpha " << alpha;
  }
  ASSERT_GT(lost_at, 0) << "tracked on into a haze of opacity 0.99";
  EXPECT_NE(why.find("too hazy"), std::string::npos) << why;
  EXPECT_GT(lost_alpha, 0.6) << "a moderate haze must be tracked through";
  ASSERT_GE(contrast.size(), 20u);
  EXPECT_NEAR(contrast[3], 1.0, 0.15);  // clear frames: the reference's contrast
  EXPECT_LT(contrast.back(), 0.25);
  // Falls with the haze (allowing frame-to-frame noise).
  EXPECT_LT(contrast[contrast.size() - 1], contrast[contrast.size() - 6]);
  EXPECT_LT(contrast[contrast.size() - 6], contrast[10]);
}

TEST(DegradedTracking, ATrackerStartedInHazeMeasuresAgainstThePassReferenceNotItsOwnStart) {
  // A tracker started at a frame seen through haze (a re-acquisition in light smoke, whose match measured its
  // contrast against a clear view) carries that contrast: the haze that follows is judged against the clear
  // reference, so a back-fill or a resumed track stops where a track from the clear keyframe would.
  const TrackingScene scene = Scene(21);
  auto hazed = [&](size_t i) { return Hazed(scene.frames[i], 0.5, i); };
  FeatureTracker own(scene.camera, scene.twin), carried(scene.camera, scene.twin);
  ASSERT_TRUE(own.Start(hazed(0), scene.gt[0]).ok());
  ASSERT_TRUE(carried.Start(hazed(0), scene.gt[0], 0.4).ok());
  for (size_t i = 1; i < scene.frames.size(); ++i) {
    StatusOr<TrackedPose> a = own.Step(hazed(i), static_cast<int64_t>(i));
    StatusOr<TrackedPose> b = carried.Step(hazed(i), static_cast<int64_t>(i));
    ASSERT_TRUE(a.ok() && b.ok()) << "frame " << i;
    EXPECT_NEAR(a->quality.contrast, 1.0, 0.15) << "frame " << i;
    EXPECT_NEAR(b->quality.contrast, 0.4 * a->quality.contrast, 0.06) << "frame " << i;
  }
}

TEST(DegradedTracking, FramesLostBeforeAReacquisitionAreTrackedBackFromIt) {
  const TrackingScene scene = Scene(90);
  // Frames 20-59 show tissue but not the twin (the camera turned away: lost, with content, long enough for the
  // search to be sparse); from 60 on the twin is back.
  std::vector<cv::Mat> frames = scene.frames;
  for (size_t i = 20; i < 60; ++i) {
    cv::Mat tissue(frames[i].size(), CV_8U);
    for (int y = 0; y < tissue.rows; ++y)
      for (int x = 0; x < tissue.cols; ++x)
        tissue.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(
            255.0 * (0.3 + 0.5 * FractalNoise(Eigen::Vector3f(x / 12.0f, y / 12.0f, 0.1f * i), 3, 99)));
    frames[i] = tissue;
  }
  const FrameSource source = [&frames](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(frames.size())) return Status::Error("frame out of range");
    return frames[static_cast<size_t>(index)];
  };
  PropagationOptions o;
  o.max_reacquire_stride = 8;
  o.loop_closure_every = 0;
  auto run = [&](int backfill) {
    PropagationOptions with = o;
    with.max_backfill_frames = backfill;
    return Propagate(source, 0, 89, scene.gt[0], scene.camera, scene.twin, with);
  };
  const PropagationResult plain = run(0);
  const PropagationResult filled = run(120);
  ASSERT_TRUE(plain.completed && filled.completed);
  ASSERT_GE(filled.reacquisitions, 1);
  std::set<int64_t> posed_plain, posed_filled;
  for (const TrackedPose& p : plain.poses) posed_plain.insert(p.index);
  for (const TrackedPose& p : filled.poses) {
    posed_filled.insert(p.index);
    EXPECT_LT(VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0], 1.0)
        << "frame " << p.index;
  }
  // Frames 60+ that the sparse search skipped are posed by the back-fill; none of the frames without the twin is.
  EXPECT_GT(filled.backfilled, 0);
  EXPECT_EQ(posed_filled.size(), posed_plain.size() + static_cast<size_t>(filled.backfilled));
  for (int64_t i = 20; i < 60; ++i) EXPECT_EQ(posed_filled.count(i), 0u) << "frame " << i << " without the twin posed";
  for (int64_t i = 60; i < 90; ++i) EXPECT_EQ(posed_filled.count(i), 1u) << "frame " << i << " not posed";
  EXPECT_EQ(filled.lost.size(), plain.lost.size() - static_cast<size_t>(filled.backfilled));
}

TEST(DegradedTracking, AShortBlackInsertIsCrossedByTheTrackerNotBySearching) {
  const TrackingScene scene = Scene(70);
  std::vector<cv::Mat> frames = scene.frames;
  for (size_t i = 30; i < 42; ++i) frames[i] = cv::Mat::zeros(frames[i].size(), CV_8U);  // 0.2 s scope out
  const FrameSource source = [&frames](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(frames.size())) return Status::Error("frame out of range");
    return frames[static_cast<size_t>(index)];
  };
  PropagationOptions o;
  o.loop_closure_every = 0;
  const PropagationResult across = Propagate(source, 0, 69, scene.gt[0], scene.camera, scene.twin, o);
  o.track_across_gap_frames = 0;
  const PropagationResult searched = Propagate(source, 0, 69, scene.gt[0], scene.camera, scene.twin, o);
  ASSERT_TRUE(across.completed && searched.completed);
  EXPECT_EQ(across.reacquisitions, 0);
  EXPECT_EQ(across.relocalisations, 0);
  EXPECT_GE(searched.reacquisitions + searched.relocalisations, 1);
  std::set<int64_t> posed;
  for (const TrackedPose& p : across.poses) {
    posed.insert(p.index);
    EXPECT_LT(VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0], 0.5)
        << "frame " << p.index;
  }
  for (int64_t i = 30; i < 42; ++i) EXPECT_EQ(posed.count(i), 0u) << "black frame " << i << " posed";
  for (int64_t i = 42; i < 70; ++i) EXPECT_EQ(posed.count(i), 1u) << "frame " << i << " not posed";
}

TEST(DegradedTracking, BackFillCrossesAShortBlackInsertIntoHazeTheTrackerGaveUpOn) {
  // Frames 20-39 seen through a thick haze (the forward track stops there: too hazy), 40-51 black (scope out),
  // clear from 52: the twin is found again at 52, and the back-fill tracks back across the black insert into the
  // haze, down to its own lower contrast limit, with a confidence that says it was hazy.
  const TrackingScene scene = Scene(80);
  std::vector<cv::Mat> frames = scene.frames;
  for (size_t i = 20; i < 40; ++i) {
    // Smoke is not a uniform grey: a veil brighter on one side keeps the frame from looking blank.
    cv::Mat veil(frames[i].size(), CV_8U);
    for (int x = 0; x < veil.cols; ++x) veil.col(x).setTo(150 + 90 * x / veil.cols);
    cv::addWeighted(scene.frames[i], 0.14, veil, 0.86, 0.0, frames[i]);
    frames[i] = Hazed(frames[i], 0.0, i);  // sensor noise
  }
  for (size_t i = 40; i < 52; ++i) frames[i] = cv::Mat::zeros(frames[i].size(), CV_8U);
  const FrameSource source = [&frames](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(frames.size())) return Status::Error("frame out of range");
    return frames[static_cast<size_t>(index)];
  };
  PropagationOptions o;
  o.loop_closure_every = 0;
  auto run = [&](double backfill_min_contrast, int across) {
    PropagationOptions with = o;
    with.backfill_min_contrast = backfill_min_contrast;
    with.track_across_gap_frames = across;
    return Propagate(source, 0, 79, scene.gt[0], scene.camera, scene.twin, with);
  };
  auto hazy_posed = [](const PropagationResult& r) {
    int n = 0;
    for (const TrackedPose& p : r.poses) n += p.index >= 20 && p.index < 40;
    return n;
  };
  const PropagationResult filled = run(o.backfill_min_contrast, o.track_across_gap_frames);
  const PropagationResult strict = run(o.tracker.min_contrast, o.track_across_gap_frames);
  const PropagationResult no_crossing = run(o.backfill_min_contrast, 0);
  ASSERT_TRUE(filled.completed && strict.completed && no_crossing.completed);
  ASSERT_GE(filled.reacquisitions, 1);
  std::printf("[ figures  ] hazy frames posed: %d of 20 (back-fill to contrast %.2f), %d (to %.2f), %d (no crossing); "
              "back-filled %d\n", hazy_posed(filled), o.backfill_min_contrast, hazy_posed(strict),
              o.tracker.min_contrast, hazy_posed(no_crossing), filled.backfilled);
  EXPECT_GE(hazy_posed(filled), 15);
  EXPECT_EQ(hazy_posed(strict), 0);
  EXPECT_EQ(hazy_posed(no_crossing), 0);
  double clear_confidence = 1, hazy_confidence = 0;
  for (const TrackedPose& p : filled.poses) {
    EXPECT_FALSE(p.index >= 40 && p.index < 52) << "black frame " << p.index << " posed";
    EXPECT_LT(VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0], 1.5)
        << "frame " << p.index;
    if (p.index >= 20 && p.index < 40) hazy_confidence = std::max(hazy_confidence, p.quality.confidence);
    if (p.index < 20) clear_confidence = std::min(clear_confidence, p.quality.confidence);
  }
  EXPECT_LT(hazy_confidence, 0.5) << "a pose through thick haze must not look as sure as a clear one";
  EXPECT_GT(clear_confidence, hazy_confidence);
}

TEST(TrackFusion, AnArrivalResidualIsSpreadOnlySinceTheTracksLastRestart) {
  // A forward track exact up to frame 59, re-acquired at 60 with a 3 mm error it keeps to the far keyframe.
  const Rigid3 truth(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 200));
  const Rigid3 off(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3, 0, 200));
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = tracks.pose1 = truth;
  for (int64_t i = 1; i <= 100; ++i) {
    TrackedPose p;
    p.index = i;
    p.cam_from_twin = i < 60 ? truth : off;
    p.quality.confidence = 1.0;
    p.quality.relocalised = i == 60;
    tracks.forward.push_back(p);
  }
  FusionOptions options;
  options.twin_radius_mm = 30;
  const IntervalFusionResult fused = FuseInterval(tracks, options);
  auto error_at = [&](int64_t frame) {
    for (const PropagatedPose& p : fused.poses)
      if (p.index == frame) return (p.cam_from_twin.translation - truth.translation).norm();
    return -1.0;
  };
  EXPECT_NEAR(fused.forward_residual_mm, 3.0, 1e-6);
  // Before the restart nothing moves (the residual did not come from there).
  EXPECT_NEAR(error_at(30), 0.0, 1e-9);
  EXPECT_NEAR(error_at(59), 0.0, 1e-9);
  // From the restart on the correction grows from what the restart's own error is worth to all of it.
  const double w = options.restart_error_frames;
  EXPECT_NEAR(error_at(60), 3.0 * (1.0 - w / (w + 40.0)), 1e-6);
  EXPECT_NEAR(error_at(99), 3.0 * (1.0 - (w + 39.0) / (w + 40.0)), 1e-6);
  EXPECT_LT(error_at(80), error_at(60));
}

}  // namespace
}  // namespace twinlabel
