// The track job on a recording with interruptions: black and blank frames get no pose and are stored as gaps,
// tracking comes back after them, and the pose export says so frame by frame.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "assets/calibration_io.h"
#include "assets/twin_io.h"
#include "assets/video_writer.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "labelling/track_job.h"
#include "tests/tracking/tracking_scene.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

TEST(TrackJobGaps, InterruptionsAreStoredAsGapsAndNeverPosed) {
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_track_gaps_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::TrackingSceneOptions o;
  o.frames = 181;
  o.seed = 23;
  o.speed = 1.5;
  const testing::TrackingScene scene = testing::MakeTrackingScene(o);
  auto is_black = [](int i) { return i >= 60 && i <= 71; };
  auto is_blank = [](int i) { return i >= 120 && i <= 125; };
  {
    VideoWriterOptions vo;
    vo.fps = 60.0;
    vo.crf = 12;
    auto writer = VideoWriter::Open((dir / "video.mp4").string(), o.width, o.height, vo);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int i = 0; i < o.frames; ++i) {
      cv::Mat bgr;
      cv::cvtColor(scene.frames[static_cast<size_t>(i)], bgr, cv::COLOR_GRAY2BGR);
      if (is_black(i)) bgr.setTo(cv::Scalar(2, 2, 2));
      if (is_blank(i)) bgr.setTo(cv::Scalar(220, 225, 230));
      ASSERT_TRUE((*writer)->Write(bgr).ok());
    }
    ASSERT_TRUE((*writer)->Close().ok());
  }
  Calibration calibration;
  calibration.left = scene.camera;
  ASSERT_TRUE(SaveCalibration((dir / "calib.yaml").string(), calibration).ok());
  auto twin_path = SaveTwin((dir / "twin").string(), scene.twin);
  ASSERT_TRUE(twin_path.ok());
  auto store = ProjectStore::Create((dir / "p.twinlabel").string());
  ASSERT_TRUE(store.ok());
  AddSequenceOptions add;
  add.video_path = (dir / "video.mp4").string();
  add.calibration_path = (dir / "calib.yaml").string();
  add.twin_path = *twin_path;
  auto added = AddSequenceFromFiles(**store, add);
  ASSERT_TRUE(added.ok()) << added.status().message();
  const int64_t seq = added->sequence.id;
  for (int64_t k : {0, 180}) {
    KeyframeRecord key;
    key.sequence_id = seq;
    key.frame = k;
    key.cam_from_twin = scene.gt[static_cast<size_t>(k)];
    ASSERT_TRUE((*store)->PutKeyframe(key).ok());
  }
  auto result = RunTrackJob(**store, TrackJobOptions());
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->tasks_failed, 0);
  EXPECT_EQ(result->num_lost_no_content, 18);
  EXPECT_EQ(result->num_interpolated, 0);

  auto poses = (*store)->ReadFramePoses(seq);
  ASSERT_TRUE(poses.ok());
  EXPECT_EQ(poses->size(), 179u - 18u);
  double worst = 0;
  for (const FramePose& p : *poses) {
    EXPECT_FALSE(is_black(static_cast<int>(p.frame)) || is_blank(static_cast<int>(p.frame))) << p.frame;
    worst = std::max(worst, testing::VertexError(scene.twin, p.cam_from_twin, scene.gt[static_cast<size_t>(p.frame)])[0]);
  }
  EXPECT_LT(worst, 3.0);
  auto gaps = (*store)->ReadTrackGaps(seq);
  ASSERT_TRUE(gaps.ok());
  ASSERT_EQ(gaps->size(), 2u);
  EXPECT_EQ((*gaps)[0].first, 60);
  EXPECT_EQ((*gaps)[0].last, 71);
  EXPECT_EQ((*gaps)[0].reason, "no_content");
  EXPECT_EQ((*gaps)[1].first, 120);
  EXPECT_EQ((*gaps)[1].last, 125);

  // The export says which frames were lost and each posed frame's state.
  auto exported = ExportPoseTrack(**store, added->sequence, PoseSelection::kAll);
  ASSERT_TRUE(exported.ok());
  ASSERT_TRUE(exported->extra.contains("gaps"));
  EXPECT_EQ(exported->extra["gaps"].size(), 2u);
  EXPECT_EQ(exported->extra["gaps"][0]["reason"], "no_content");
  for (const PoseTrackFrame& f : exported->frames) {
    const std::string state = f.extra.value("state", "");
    EXPECT_TRUE(state == "keyframe" || state == "tracked" || state == "reacquired") << f.index << " " << state;
  }

  // Nothing changed: the re-run skips the task and keeps the gaps.
  auto again = RunTrackJob(**store, TrackJobOptions());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->tasks_skipped, 1);
  gaps = (*store)->ReadTrackGaps(seq);
  ASSERT_TRUE(gaps.ok());
  EXPECT_EQ(gaps->size(), 2u);
  store->reset();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace twinlabel
