#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "tests/tracking/tracking_scene.h"
#include "tracking/pose_propagation.h"

namespace twinlabel {
namespace {

using testing::MakeTrackingScene;
using testing::TrackingScene;
using testing::TrackingSceneOptions;
using testing::VertexError;

FrameSource SceneFrames(const TrackingScene& scene) {
  return [&scene](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(scene.frames.size())) return Status::Error("frame out of range");
    return scene.frames[static_cast<size_t>(index)];
  };
}

struct Figures {
  double mean_mm = 0;   // mean over frames of the mean vertex error
  double max_mm = 0;    // worst vertex error of any frame
  double max_rot_deg = 0;
  double mean_rot_deg = 0;
  size_t frames = 0;
};

Figures Measure(const TrackingScene& scene, const std::vector<PropagatedPose>& poses) {
  Figures f;
  for (const PropagatedPose& p : poses) {
    const Eigen::Vector2d e = VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)]);
    f.mean_mm += e[0];
    f.max_mm = std::max(f.max_mm, e[1]);
    const double rot = RotationDistance(p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)]) * 180.0 / M_PI;
    f.max_rot_deg = std::max(f.max_rot_deg, rot);
    f.mean_rot_deg += rot;
    ++f.frames;
  }
  if (f.frames) {
    f.mean_mm /= static_cast<double>(f.frames);
    f.mean_rot_deg /= static_cast<double>(f.frames);
  }
  return f;
}

void Print(const char* name, const Figures& f, double seconds) {
  std::printf("[ figures  ] %s: %zu frames, vertex error mean %.3f mm max %.3f mm, rotation error mean %.3f deg "
              "max %.3f deg, %.2f s\n", name, f.frames, f.mean_mm, f.max_mm, f.mean_rot_deg, f.max_rot_deg, seconds);
}

IntervalTrackingResult RunInterval(const TrackingScene& scene, int64_t k0, int64_t k1, double* seconds,
                                   const PropagationOptions& options = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  IntervalTrackingResult r = TrackInterval(SceneFrames(scene), k0, scene.gt[static_cast<size_t>(k0)], k1,
                                           scene.gt[static_cast<size_t>(k1)], scene.camera, scene.twin, options);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

TEST(Propagation, SmoothIntervalIsAccurate) {
  TrackingSceneOptions o;
  o.frames = 301;
  const TrackingScene scene = MakeTrackingScene(o);
  double seconds = 0;
  const IntervalTrackingResult r = RunInterval(scene, 0, 300, &seconds);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_TRUE(r.forward.completed) << r.forward.stop_reason;
  EXPECT_TRUE(r.backward.completed) << r.backward.stop_reason;
  EXPECT_TRUE(r.fusion.forward_reached);
  EXPECT_TRUE(r.fusion.backward_reached);
  ASSERT_EQ(r.fusion.poses.size(), 299u);
  EXPECT_EQ(r.fusion.num_fused, 299);
  const Figures f = Measure(scene, r.fusion.poses);
  Print("smooth 320x256, keyframes 0/300", f, seconds);
  EXPECT_LE(f.mean_mm, 2.0);
  EXPECT_LE(f.mean_rot_deg, 1.0);
  EXPECT_LE(f.max_rot_deg, 1.5);
  // Un-fused forward tracking alone drifts, but stays near the truth on this easy scene.
  std::vector<PropagatedPose> forward_only = OpenEndPoses(r.forward.poses, true);
  const Figures ff = Measure(scene, forward_only);
  Print("smooth forward only", ff, 0);
  EXPECT_LE(ff.mean_mm, 5.0);
  for (const PropagatedPose& p : r.fusion.poses) {
    EXPECT_GT(p.quality.confidence, 0.3);
    EXPECT_GT(p.quality.inliers, 20);
    EXPECT_LT(p.quality.median_reprojection_px, 1.0);
  }
}

TEST(Propagation, FastIntervalIsAccurate) {
  TrackingSceneOptions o;
  o.frames = 301;
  o.speed = 3.0;
  o.seed = 11;
  const TrackingScene scene = MakeTrackingScene(o);
  double seconds = 0;
  const IntervalTrackingResult r = RunInterval(scene, 0, 300, &seconds);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.fusion.poses.size(), 299u);
  EXPECT_EQ(r.fusion.num_interpolated, 0);
  const Figures f = Measure(scene, r.fusion.poses);
  Print("fast 320x256, keyframes 0/300", f, seconds);
  EXPECT_LE(f.mean_mm, 3.0);
  EXPECT_LE(f.mean_rot_deg, 1.0);
  EXPECT_LE(f.max_rot_deg, 1.5);
}

// Once the features that survived from before the occlusion run out, fresh features detected under the bar must
// not carry the pose: they follow the bar with a small reprojection error (the founding session saw 6.8 mm mean,
// frame 70 off by 8.8 mm at confidence 1, when the tracker fell back to them).
TEST(Propagation, OccludedFramesAreAccurateOrFlagged) {
  TrackingSceneOptions o;
  o.frames = 151;
  o.occluder_from = 40;
  o.occluder_to = 100;
  o.seed = 5;
  const TrackingScene scene = MakeTrackingScene(o);
  double seconds = 0;
  const IntervalTrackingResult r = RunInterval(scene, 0, 150, &seconds);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  // Every frame is posed or, when the twin could not be found again soon enough, part of a gap.
  ASSERT_EQ(static_cast<int>(r.fusion.poses.size()) + r.fusion.num_lost, 149);
  int flagged = 0;
  std::vector<PropagatedPose> occluded;
  for (const PropagatedPose& p : r.fusion.poses) {
    const double e = VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0];
    const bool low_quality = p.quality.confidence < 0.3 || p.provenance == PoseProvenance::kInterpolated;
    if (low_quality) ++flagged;
    EXPECT_TRUE(e <= 5.0 || low_quality) << "frame " << p.index << " error " << e << " mm, confidence "
                                         << p.quality.confidence;
    if (p.index >= o.occluder_from && p.index <= o.occluder_to) occluded.push_back(p);
  }
  const Figures f = Measure(scene, occluded);
  Print("occlusion 320x256, occluded frames 40-100", f, seconds);
  std::printf("[ figures  ] occlusion: %d low-quality frames\n", flagged);
  EXPECT_LE(f.mean_mm, 2.0);
}

TEST(Propagation, DistortedVideoIsTrackedThroughTheLensModel) {
  TrackingSceneOptions o;
  o.frames = 121;
  o.distortion = true;
  o.seed = 3;
  const TrackingScene scene = MakeTrackingScene(o);
  ASSERT_TRUE(scene.camera.HasDistortion());
  double seconds = 0;
  const IntervalTrackingResult r = RunInterval(scene, 0, 120, &seconds);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.fusion.poses.size(), 119u);
  const Figures f = Measure(scene, r.fusion.poses);
  Print("smooth with distortion 320x256, keyframes 0/120", f, seconds);
  EXPECT_LE(f.mean_mm, 2.0);
  EXPECT_LE(f.mean_rot_deg, 1.0);
  EXPECT_LE(f.max_rot_deg, 1.5);
  // The residual at the far keyframe shows the forward track alone was already close (no lens-model bias).
  EXPECT_LT(r.fusion.forward_residual_mm, 5.0);
}

TEST(Propagation, OpenEndTracksBackwardOnlyAndStopsWhereTheVideoGoesBlank) {
  TrackingSceneOptions o;
  o.frames = 101;
  o.seed = 9;
  TrackingScene scene = MakeTrackingScene(o);
  // Backward from keyframe 60 to frame 0: one direction, tracked_backward.
  StatusOr<OpenEndResult> before_result =
      TrackOpenEnd(SceneFrames(scene), 60, scene.gt[60], 0, scene.camera, scene.twin, PropagationOptions());
  ASSERT_TRUE(before_result.ok()) << before_result.status().message();
  const std::vector<PropagatedPose>* before = &before_result->poses;
  ASSERT_EQ(before->size(), 60u);
  EXPECT_EQ(before->front().index, 0);
  EXPECT_EQ(before->back().index, 59);
  EXPECT_TRUE(before_result->gaps.empty());
  for (const PropagatedPose& p : *before) EXPECT_EQ(p.provenance, PoseProvenance::kTrackedBackward);
  EXPECT_LE(Measure(scene, *before).mean_mm, 2.0);

  // Forward from keyframe 20 into frames that carry no image: it must stop, not invent poses.
  for (size_t i = 70; i < scene.frames.size(); ++i) scene.frames[i].setTo(cv::Scalar(90));
  StatusOr<OpenEndResult> after_result =
      TrackOpenEnd(SceneFrames(scene), 20, scene.gt[20], 100, scene.camera, scene.twin, PropagationOptions());
  ASSERT_TRUE(after_result.ok()) << after_result.status().message();
  const std::vector<PropagatedPose>* after = &after_result->poses;
  ASSERT_FALSE(after->empty());
  EXPECT_GE(after->back().index, 60);
  for (const PropagatedPose& p : *after) {
    EXPECT_LT(p.index, 70) << "a pose was invented for a blank frame";
    EXPECT_EQ(p.provenance, PoseProvenance::kTrackedForward);
  }
  // The blank frames are a gap without content.
  ASSERT_FALSE(after_result->gaps.empty());
  EXPECT_EQ(after_result->gaps.back().last, 100);
  EXPECT_EQ(after_result->gaps.back().reason, GapReason::kNoContent);
}

TEST(Propagation, StartFailsWhenTheTwinIsOutsideTheImage) {
  TrackingSceneOptions o;
  o.frames = 5;
  const TrackingScene scene = MakeTrackingScene(o);
  const Rigid3 away(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2000.0, 0.0, 170.0));
  const PropagationResult r =
      Propagate(SceneFrames(scene), 0, 4, away, scene.camera, scene.twin, PropagationOptions());
  EXPECT_TRUE(r.poses.empty());
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.stop_reason.find("covers almost none"), std::string::npos) << r.stop_reason;
}

TEST(Propagation, CancelStopsPromptly) {
  TrackingSceneOptions o;
  o.frames = 40;
  const TrackingScene scene = MakeTrackingScene(o);
  std::atomic<bool> cancel{false};
  PropagationHooks hooks;
  hooks.cancel = &cancel;
  int64_t seen = 0;
  hooks.progress = [&](int64_t n) {
    seen = n;
    if (n == 10) cancel = true;
  };
  const PropagationResult r =
      Propagate(SceneFrames(scene), 0, 39, scene.gt[0], scene.camera, scene.twin, PropagationOptions(), hooks);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(seen, 10);
  EXPECT_EQ(r.poses.size(), 10u);
}

}  // namespace
}  // namespace twinlabel
