// Drift-free re-acquisition: a pose found in the view database is refined against the view's appearance (ORB
// keypoints alone are good to a pixel or so), keyframe views are preferred, and while tracking the image is matched
// against the pass's own keyframe view (loop closure) so that drift built up along the track is reset.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tests/tracking/tracking_scene.h"
#include "tracking/pose_propagation.h"
#include "tracking/track_fusion.h"
#include "tracking/view_database.h"

namespace twinlabel {
namespace {

using testing::MakeTrackingScene;
using testing::TrackingScene;
using testing::TrackingSceneOptions;
using testing::VertexError;

TrackingScene Scene() {
  TrackingSceneOptions o;
  o.frames = 161;
  o.speed = 2.0;
  o.seed = 11;
  return MakeTrackingScene(o);
}

FrameSource Frames(const TrackingScene& scene) {
  return [&scene](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(scene.frames.size())) return Status::Error("frame out of range");
    return scene.frames[static_cast<size_t>(index)];
  };
}

// A pose `mm` millimetres off along x (and as many tenths of a degree about y) from `pose`.
Rigid3 Off(const Rigid3& pose, double mm) {
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(mm * 0.1 * M_PI / 180.0, Eigen::Vector3d::UnitY())),
                     Eigen::Vector3d(mm, 0, 0));
  return delta * pose;
}

TEST(ViewDatabase, RefinedMatchesGiveAMoreAccuratePoseThanTheKeypoints) {
  const TrackingScene scene = Scene();
  ViewDatabaseOptions plain;
  plain.refine_matches = false;
  ViewDatabase refined_db(scene.camera, scene.twin), plain_db(scene.camera, scene.twin, plain);
  for (ViewDatabase* db : {&refined_db, &plain_db}) ASSERT_TRUE(db->AddView(scene.frames[0], scene.gt[0], 0, true));
  double refined_sum = 0, plain_sum = 0;
  int n = 0;
  for (int f : {8, 16, 24, 32, 40}) {
    StatusOr<Reacquisition> a = refined_db.Reacquire(scene.frames[static_cast<size_t>(f)]);
    StatusOr<Reacquisition> b = plain_db.Reacquire(scene.frames[static_cast<size_t>(f)]);
    ASSERT_TRUE(a.ok() && b.ok()) << "frame " << f;
    EXPECT_GE(a->refined, 18) << "frame " << f;
    EXPECT_EQ(b->refined, 0);
    const double ea = VertexError(scene.twin, a->cam_from_twin, scene.gt[static_cast<size_t>(f)])[0];
    const double eb = VertexError(scene.twin, b->cam_from_twin, scene.gt[static_cast<size_t>(f)])[0];
    std::printf("[ figures  ] frame %d: refined %d inliers %.3f mm (%.2f px), keypoints %.3f mm (%.2f px)\n", f,
                a->refined, ea, a->median_px, eb, b->median_px);
    refined_sum += ea;
    plain_sum += eb;
    ++n;
  }
  EXPECT_LT(refined_sum / n, 0.6 * plain_sum / n);
  EXPECT_LT(refined_sum / n, 0.5);
}

TEST(ViewDatabase, AKeyframeViewIsPreferredAndMatchKeyframeUsesOnlyThatKeyframe) {
  const TrackingScene scene = Scene();
  ViewDatabase db(scene.camera, scene.twin);
  // A tracked view 3 mm off right next to the query and the keyframe view a little further.
  ASSERT_TRUE(db.AddView(scene.frames[0], scene.gt[0], 0, true));
  ASSERT_TRUE(db.AddView(scene.frames[20], Off(scene.gt[20], 3.0), 20, false));
  StatusOr<Reacquisition> r = db.Reacquire(scene.frames[16]);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->keyframe_view);
  EXPECT_EQ(r->view_frame, 0);
  EXPECT_LT(VertexError(scene.twin, r->cam_from_twin, scene.gt[16])[0], 0.6);
  // Loop closure from a drifted tracked pose: the keyframe's exact pose comes back.
  StatusOr<Reacquisition> c = db.MatchKeyframe(scene.frames[16], 0, Off(scene.gt[16], 3.0));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_TRUE(c->keyframe_view);
  EXPECT_LT(VertexError(scene.twin, c->cam_from_twin, scene.gt[16])[0], 0.6);
  EXPECT_GT(c->sigma_mm, 0.0);
  EXPECT_LT(c->sigma_mm, 0.5);
  // No twin to see: no closure.
  cv::Mat hazy = scene.frames[16].clone();
  cv::GaussianBlur(hazy, hazy, cv::Size(0, 0), 25.0);
  EXPECT_FALSE(db.MatchKeyframe(hazy, 0, scene.gt[16]).ok());
  // Only a keyframe view of the frame asked for is used: frame 20's view is a tracked one.
  EXPECT_FALSE(db.MatchKeyframe(scene.frames[16], 20, scene.gt[16]).ok());
  EXPECT_FALSE(db.MatchKeyframe(scene.frames[16], 5, scene.gt[16]).ok());
}

// A track re-acquired after an interruption against a tracked view that had drifted 2.5 mm (the nearest view, so it
// is chosen when keyframe views get no preference): loop closure against the pass's own keyframe puts it back, and
// without it the offset stays. Frames 30-39 are black.
TEST(LoopClosure, ATrackThatInheritedDriftIsPutBackOnItsKeyframe) {
  const TrackingScene scene = Scene();
  std::vector<cv::Mat> video = scene.frames;
  cv::RNG rng(5);
  for (int i = 30; i < 40; ++i) {
    video[static_cast<size_t>(i)] = cv::Mat(scene.camera.height, scene.camera.width, CV_8U, cv::Scalar(2));
    cv::Mat noise(video[static_cast<size_t>(i)].size(), CV_8U);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 4);
    video[static_cast<size_t>(i)] += noise;
  }
  const FrameSource frames = [&video](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(video.size())) return Status::Error("frame out of range");
    return video[static_cast<size_t>(index)];
  };
  auto run = [&](int every, PropagationResult* out) {
    PropagationOptions o;
    o.loop_closure_every = every;
    o.max_lost_frames = 0;                 // straight to the view database after the loss
    o.track_across_gap_frames = 0;         // (not across the black frames by the tracker itself)
    o.database.keyframe_preference = 1.0;  // the nearest (drifted) view wins
    TrackingMemory memory(scene.camera, scene.twin, o);
    if (!memory.database().AddView(scene.frames[42], Off(scene.gt[42], 2.5), 42, false)) return -1.0;
    *out = Propagate(frames, 0, 80, scene.gt[0], scene.camera, scene.twin, o, {}, &memory);
    double sum = 0;
    int n = 0;
    for (const TrackedPose& p : out->poses) {
      if (p.index < 60) continue;
      sum += VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.index)])[0];
      ++n;
    }
    return n > 0 ? sum / n : -1.0;
  };
  PropagationResult with, without;
  const double e_with = run(10, &with), e_without = run(0, &without);
  std::printf("[ figures  ] frames 60-80 after a re-acquisition 2.5 mm off: %.3f mm with loop closure (%d of %d "
              "attempts, %.1f ms each), %.3f mm without\n",
              e_with, with.loop_closures, with.loop_closure_attempts,
              with.loop_closure_attempts ? with.loop_closure_ms / with.loop_closure_attempts : 0.0, e_without);
  ASSERT_TRUE(with.completed && without.completed);
  EXPECT_GE(with.reacquisitions, 1);
  EXPECT_GE(without.reacquisitions, 1);
  EXPECT_GE(with.loop_closures, 1);
  EXPECT_EQ(without.loop_closures, 0);
  EXPECT_GT(e_without, 1.5);
  EXPECT_LT(e_with, 0.5);
  // A closure is stored as a re-acquired frame; frames 30-39 stay without a pose.
  int relocalised = 0;
  for (const TrackedPose& p : with.poses) {
    relocalised += p.quality.relocalised;
    EXPECT_FALSE(p.index >= 30 && p.index < 40) << "frame " << p.index;
  }
  EXPECT_GE(relocalised, with.loop_closures + with.reacquisitions);
}

}  // namespace
}  // namespace twinlabel
