// Loss and re-acquisition: frames without content get no pose, the twin is found again after an interruption by
// the view database (no prior pose), and a burned-in overlay is learned and kept out of the features.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <set>

#include "tests/tracking/tracking_scene.h"
#include "tracking/pose_propagation.h"
#include "tracking/static_overlay.h"
#include "tracking/view_database.h"

namespace twinlabel {
namespace {

using testing::MakeTrackingScene;
using testing::TrackingScene;
using testing::TrackingSceneOptions;
using testing::VertexError;

// A recording cut from a scene: frame i of the video shows scene frame source[i] (-1: black, -2: blank grey).
struct CutVideo {
  std::vector<int> source;
  std::vector<cv::Mat> frames;
  std::vector<Rigid3> gt;  // valid where source >= 0
};

CutVideo Cut(const TrackingScene& scene, const std::vector<int>& source) {
  CutVideo v;
  v.source = source;
  cv::RNG rng(3);
  for (int s : source) {
    if (s >= 0) {
      v.frames.push_back(scene.frames[static_cast<size_t>(s)]);
      v.gt.push_back(scene.gt[static_cast<size_t>(s)]);
      continue;
    }
    cv::Mat image(scene.camera.height, scene.camera.width, CV_8U, cv::Scalar(s == -1 ? 3 : 205));
    cv::Mat noise(image.size(), CV_8U);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 4);
    image += noise;
    v.frames.push_back(image);
    v.gt.push_back(Rigid3::Identity());
  }
  return v;
}

FrameSource Frames(const CutVideo& v) {
  return [&v](int64_t index) -> StatusOr<cv::Mat> {
    if (index < 0 || index >= static_cast<int64_t>(v.frames.size())) return Status::Error("frame out of range");
    return v.frames[static_cast<size_t>(index)];
  };
}

TEST(ViewDatabase, FindsTheTwinFarFromTheStoredViewAndRefusesAnImageWithoutIt) {
  TrackingSceneOptions o;
  o.frames = 241;
  o.speed = 2.0;
  o.seed = 11;
  const TrackingScene scene = MakeTrackingScene(o);
  ViewDatabase database(scene.camera, scene.twin);
  ASSERT_TRUE(database.AddView(scene.frames[0], scene.gt[0], 0, true));
  ASSERT_TRUE(database.AddView(scene.frames[120], scene.gt[120], 120, false));
  // Frames between and beyond the views: no prior pose is given.
  int found = 0;
  for (int f : {40, 80, 160, 200}) {
    StatusOr<Reacquisition> r = database.Reacquire(scene.frames[static_cast<size_t>(f)]);
    if (!r.ok()) {
      std::printf("[ figures  ] frame %d: %s\n", f, r.status().message().c_str());
      continue;
    }
    const double e = VertexError(scene.twin, r->cam_from_twin, scene.gt[static_cast<size_t>(f)])[0];
    std::printf("[ figures  ] frame %d: re-acquired from view %lld, %d of %d matches, %.2f px, error %.2f mm\n", f,
                static_cast<long long>(r->view_frame), r->inliers, r->matches, r->median_px, e);
    EXPECT_LT(e, 3.0) << "frame " << f;
    ++found;
  }
  EXPECT_GE(found, 3);
  // An image whose texture is gone (heavy blur: smoke, a lens smeared) gives no pose.
  cv::Mat no_twin = scene.frames[60].clone();
  cv::GaussianBlur(no_twin, no_twin, cv::Size(0, 0), 25.0);
  EXPECT_FALSE(database.Reacquire(no_twin).ok());
}

TEST(Reacquisition, InterruptionsGetNoPoseAndTrackingComesBack) {
  TrackingSceneOptions o;
  o.frames = 400;
  o.speed = 2.0;
  o.seed = 4;
  const TrackingScene scene = MakeTrackingScene(o);
  // 0-69 scene, 70-81 black (the scope out), 82-139 the scene 70 frames later (it moved meanwhile),
  // 140-147 blank, 148-219 the scene again.
  std::vector<int> source;
  for (int i = 0; i < 70; ++i) source.push_back(i);
  for (int i = 0; i < 12; ++i) source.push_back(-1);
  for (int i = 0; i < 58; ++i) source.push_back(152 + i);
  for (int i = 0; i < 8; ++i) source.push_back(-2);
  for (int i = 0; i < 72; ++i) source.push_back(218 + i);
  const CutVideo video = Cut(scene, source);
  const int64_t last = static_cast<int64_t>(source.size()) - 1;
  const auto t0 = std::chrono::steady_clock::now();
  const IntervalTrackingResult r = TrackInterval(Frames(video), 0, video.gt[0], last, video.gt[last], scene.camera,
                                                 scene.twin, PropagationOptions());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  std::set<int64_t> posed;
  double sum = 0;
  int tracked = 0, content = 0;
  for (const PropagatedPose& p : r.fusion.poses) {
    posed.insert(p.index);
    ASSERT_GE(video.source[static_cast<size_t>(p.index)], 0) << "frame " << p.index << " has no content but a pose";
    const double e = VertexError(scene.twin, p.cam_from_twin, video.gt[static_cast<size_t>(p.index)])[0];
    sum += e;
    EXPECT_LT(e, 5.0) << "frame " << p.index;
    if (p.provenance != PoseProvenance::kInterpolated) ++tracked;
  }
  for (int64_t i = 1; i < last; ++i) content += video.source[static_cast<size_t>(i)] >= 0;
  // Every frame without content is in a no_content gap.
  std::set<int64_t> no_content;
  for (const TrackGapSpan& g : r.fusion.gaps)
    for (int64_t i = g.first; i <= g.last; ++i) {
      EXPECT_EQ(posed.count(i), 0u);
      if (g.reason == GapReason::kNoContent) no_content.insert(i);
    }
  for (int64_t i = 1; i < last; ++i)
    if (video.source[static_cast<size_t>(i)] < 0) {
      EXPECT_EQ(no_content.count(i), 1u) << "frame " << i;
    }
  std::printf("[ figures  ] interruptions 320x256: %d of %d frames with content tracked, mean error %.3f mm, "
              "forward %d re-acquisitions (%d database searches, %.1f ms each), backward %d, %.2f s\n",
              tracked, content, posed.empty() ? 0.0 : sum / posed.size(), r.forward.reacquisitions,
              r.forward.reacquire_attempts,
              r.forward.reacquire_attempts ? r.forward.reacquire_ms / r.forward.reacquire_attempts : 0.0,
              r.backward.reacquisitions, seconds);
  // The tracker crosses a short insert itself when its features are still in reach (the 8 blank frames, 9 frames
  // of motion); after the black one the scene is 82 frames on and is found again by relocalisation.
  EXPECT_GE(r.forward.relocalisations, 1);
  EXPECT_GE(tracked, static_cast<int>(0.95 * content));
  EXPECT_LT(sum / std::max<size_t>(1, posed.size()), 2.0);
}

TEST(Reacquisition, TheViewDatabaseAloneFindsTheTwinAgainAfterEachInterruption) {
  TrackingSceneOptions o;
  o.frames = 330;
  o.speed = 2.0;
  o.seed = 8;
  const TrackingScene scene = MakeTrackingScene(o);
  // Two black gaps, each followed by a jump of 60 scene frames.
  std::vector<int> source;
  for (int i = 0; i < 60; ++i) source.push_back(i);
  for (int i = 0; i < 10; ++i) source.push_back(-1);
  for (int i = 120; i < 180; ++i) source.push_back(i);
  for (int i = 0; i < 10; ++i) source.push_back(-1);
  for (int i = 240; i < 300; ++i) source.push_back(i);
  const CutVideo video = Cut(scene, source);
  PropagationOptions options;
  options.max_lost_frames = 0;  // no local relocalisation: only the database with no prior
  const PropagationResult r =
      Propagate(Frames(video), 0, static_cast<int64_t>(source.size()) - 1, video.gt[0], scene.camera, scene.twin,
                options);
  ASSERT_TRUE(r.completed) << r.stop_reason;
  EXPECT_EQ(r.reacquisitions, 2);
  EXPECT_EQ(static_cast<int>(r.lost.size()), 20);
  double worst = 0;
  for (const TrackedPose& p : r.poses)
    worst = std::max(worst, VertexError(scene.twin, p.cam_from_twin, video.gt[static_cast<size_t>(p.index)])[0]);
  std::printf("[ figures  ] database re-acquisition: %zu poses, worst mean vertex error %.2f mm, %.1f ms per search\n",
              r.poses.size(), worst, r.reacquire_attempts ? r.reacquire_ms / r.reacquire_attempts : 0.0);
  EXPECT_LT(worst, 3.0);
}

TEST(Reacquisition, OpenEndReportsItsGapsAndNeverStops) {
  TrackingSceneOptions o;
  o.frames = 160;
  o.seed = 6;
  const TrackingScene scene = MakeTrackingScene(o);
  std::vector<int> source;
  for (int i = 0; i < 60; ++i) source.push_back(i);
  for (int i = 0; i < 10; ++i) source.push_back(-1);
  for (int i = 70; i < 130; ++i) source.push_back(i);
  const CutVideo video = Cut(scene, source);
  StatusOr<OpenEndResult> r = TrackOpenEnd(Frames(video), 10, video.gt[10], 129, scene.camera, scene.twin,
                                           PropagationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->track.completed);
  ASSERT_FALSE(r->poses.empty());
  EXPECT_GE(r->poses.back().index, 125);
  for (const PropagatedPose& p : r->poses) {
    EXPECT_FALSE(p.index >= 60 && p.index < 70) << "a pose on black frame " << p.index;
    EXPECT_LT(VertexError(scene.twin, p.cam_from_twin, video.gt[static_cast<size_t>(p.index)])[0], 3.0);
  }
  bool black_gap = false;
  for (const TrackGapSpan& g : r->gaps) black_gap |= g.reason == GapReason::kNoContent && g.first == 60 && g.last == 69;
  EXPECT_TRUE(black_gap);
}

TEST(StaticOverlay, LearnsBurnedInTextAndLeavesTheMovingSceneAlone) {
  TrackingSceneOptions o;
  o.frames = 160;  // every 4th frame is compared: 39 comparisons, past the 30 needed
  o.speed = 2.0;
  const TrackingScene scene = MakeTrackingScene(o);
  StaticOverlay overlay(scene.camera.width, scene.camera.height);
  const cv::Rect text_box(8, 8, 120, 22);
  cv::RNG rng(5);
  for (size_t i = 0; i < scene.frames.size(); ++i) {
    // The camera moves (the whole picture shifts) and the sensor adds noise; the overlay is drawn afterwards.
    cv::Mat framed;
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 6 * std::sin(0.05 * i), 0, 1, 4 * std::cos(0.04 * i));
    cv::warpAffine(scene.frames[i], framed, shift, scene.frames[i].size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    cv::Mat noise(framed.size(), CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
    framed.convertTo(framed, CV_16S);
    framed += noise;
    framed.convertTo(framed, CV_8U);
    cv::rectangle(framed, text_box, cv::Scalar(20), cv::FILLED);
    cv::putText(framed, "CAM1 00:12", cv::Point(12, 25), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(240), 1);
    overlay.Add(framed);
  }
  ASSERT_FALSE(overlay.Mask().empty());
  const cv::Mat& mask = overlay.Mask();
  EXPECT_GT(cv::countNonZero(mask(text_box)), text_box.area() / 3);
  // Outside the box (grown by the mask's margin) almost nothing is masked.
  cv::Mat outside = mask.clone();
  cv::rectangle(outside, cv::Rect(0, 0, text_box.br().x + 12, text_box.br().y + 12), cv::Scalar(0), cv::FILLED);
  EXPECT_LT(cv::countNonZero(outside), outside.total() / 50);
}

TEST(TrackFusion, LongRunsAndRunsWithoutContentAreGapsNotInterpolations) {
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = Rigid3::Identity();
  tracks.pose1 = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(10, 0, 0));
  auto pose_at = [](int64_t i) {
    TrackedPose p;
    p.index = i;
    p.cam_from_twin = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * i, 0, 0));
    p.quality.confidence = 0.9;
    return p;
  };
  // Tracked: 1-19, 25-39, 42-49, 80-99. Missing: 20-24 (short, with content: bridged), 40-41 (short, but 41 has no
  // content: never bridged), 50-79 (longer than the limit).
  for (int64_t i = 1; i < 20; ++i) tracks.forward.push_back(pose_at(i));
  for (int64_t i = 25; i < 50; ++i) tracks.forward.push_back(pose_at(i));
  for (int64_t i = 80; i < 100; ++i) tracks.backward.push_back(pose_at(i));
  tracks.forward.erase(std::remove_if(tracks.forward.begin(), tracks.forward.end(),
                                      [](const TrackedPose& p) { return p.index == 40 || p.index == 41; }),
                       tracks.forward.end());
  tracks.no_content = {41};
  FusionOptions options;
  options.max_interpolated_frames = 10;
  const IntervalFusionResult r = FuseInterval(tracks, options);
  std::set<int64_t> interpolated, posed;
  for (const PropagatedPose& p : r.poses) {
    posed.insert(p.index);
    if (p.provenance == PoseProvenance::kInterpolated) interpolated.insert(p.index);
  }
  EXPECT_EQ(interpolated, (std::set<int64_t>{20, 21, 22, 23, 24}));
  for (int64_t i = 50; i < 80; ++i) EXPECT_EQ(posed.count(i), 0u) << i;
  EXPECT_EQ(posed.count(40), 0u);
  EXPECT_EQ(posed.count(41), 0u);
  ASSERT_EQ(r.gaps.size(), 3u);
  EXPECT_EQ(r.gaps[0].first, 40);
  EXPECT_EQ(r.gaps[0].reason, GapReason::kNotFound);
  EXPECT_EQ(r.gaps[1].first, 41);
  EXPECT_EQ(r.gaps[1].reason, GapReason::kNoContent);
  EXPECT_EQ(r.gaps[2].first, 50);
  EXPECT_EQ(r.gaps[2].last, 79);
  EXPECT_EQ(r.num_lost, 32);
}

}  // namespace
}  // namespace twinlabel
