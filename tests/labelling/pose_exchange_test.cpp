#include "labelling/pose_exchange.h"

#include <gtest/gtest.h>

#include <random>

#include "labelling/project_summary.h"
#include "labelling/tracked_poses.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::TempDir;

class PoseExchangeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = ProjectStore::Create(dir_.File("p.twinlabel"));
    ASSERT_TRUE(store.ok()) << store.status().message();
    store_ = std::move(*store);
    SequenceRecord s;
    s.video_path = "v.mp4";
    s.frame_count = 100;
    s.fps = 50;
    s.width = 320;
    s.height = 240;
    s.fx = s.fy = 300;
    s.cx = 159.5;
    s.cy = 119.5;
    seq_ = *store_->GetSequence(*store_->AddSequence(s));
    track_.camera = *CameraModel::FromK((Eigen::Matrix3d() << 300, 0, 159.5, 0, 300, 119.5, 0, 0, 1).finished(),
                                        320, 240);
    track_.fps = 50;
    std::mt19937 rng(21);
    for (int f : {0, 25, 50, 99}) {
      PoseTrackFrame frame;
      frame.index = f;
      frame.cam_from_twin = RandomPose(rng);
      track_.frames.push_back(frame);
    }
    track_.frames[1].extra["note"] = "renal vein";
    track_.frames[1].extra["phase"] = "vascular_dissection";
  }

  TempDir dir_;
  std::unique_ptr<ProjectStore> store_;
  SequenceRecord seq_;
  PoseTrack track_;
};

TEST(FrameList, ParsesListsAndRanges) {
  auto frames = ParseFrameList("600, 0,300,300");
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(*frames, (std::vector<int64_t>{0, 300, 600}));
  frames = ParseFrameList("0-900:300,5");
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(*frames, (std::vector<int64_t>{0, 5, 300, 600, 900}));
  EXPECT_EQ(ParseFrameList("10-12")->size(), 3u);
  for (const char* bad : {"", "a", "-3", "5-2", "1-4:0", "1.5", "3,x"}) EXPECT_FALSE(ParseFrameList(bad).ok()) << bad;
}

TEST_F(PoseExchangeTest, ImportSelectedFramesKeepsNotesAndPhases) {
  KeyframeImportOptions options;
  options.frames = {25, 99};
  auto result = ImportKeyframesFromTrack(*store_, seq_, track_, options, "track.json");
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->imported, 2);
  EXPECT_TRUE(result->warnings.empty());
  auto keys = store_->ListKeyframes(seq_.id);
  ASSERT_EQ(keys->size(), 2u);
  EXPECT_EQ((*keys)[0].frame, 25);
  EXPECT_EQ((*keys)[0].source, PoseSource::kImported);
  EXPECT_EQ((*keys)[0].note, "renal vein");
  EXPECT_EQ((*keys)[0].phase, SurgicalPhase::kVascularDissection);
  EXPECT_TRUE((*keys)[1].cam_from_twin.IsApprox(track_.frames[3].cam_from_twin, 1e-12, 1e-12));
  auto audit = store_->ReadAudit();
  EXPECT_EQ(audit->back().action, "import_keyframes");
  EXPECT_NE(audit->back().after_json.find("track.json"), std::string::npos);
  options.frames = {25, 26};
  auto missing = ImportKeyframesFromTrack(*store_, seq_, track_, options, "track.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("26"), std::string::npos);
}

TEST_F(PoseExchangeTest, ImportWarnsAboutAnotherCameraAndRefusesFramesBeyondTheVideo) {
  PoseTrack other = track_;
  other.camera.fx = 400;
  auto result = ImportKeyframesFromTrack(*store_, seq_, other, {}, "other.json");
  ASSERT_TRUE(result.ok());
  ASSERT_EQ(result->warnings.size(), 1u);
  EXPECT_NE(result->warnings[0].find("focal length"), std::string::npos);
  other.frames.back().index = 100;  // the sequence has frames 0..99
  const size_t before = store_->ListKeyframes(seq_.id)->size();
  auto beyond = ImportKeyframesFromTrack(*store_, seq_, other, {}, "other.json");
  ASSERT_FALSE(beyond.ok());
  EXPECT_NE(beyond.status().message().find("beyond the end"), std::string::npos) << beyond.status().message();
  EXPECT_EQ(store_->ListKeyframes(seq_.id)->size(), before);
}

TEST_F(PoseExchangeTest, ExportSelectsAndLabelsSources) {
  ASSERT_TRUE(ImportKeyframesFromTrack(*store_, seq_, track_, {}, "track.json").ok());
  std::vector<PropagatedPose> tracked;
  for (int f = 0; f < 100; ++f) {
    PropagatedPose p;
    p.index = f;
    p.cam_from_twin.translation.z() = 100 + f;
    p.provenance = f < 50 ? PoseProvenance::kTrackedForward : PoseProvenance::kFused;
    p.quality.inliers = f;
    p.quality.median_reprojection_px = 0.4;
    p.quality.confidence = 0.8;
    tracked.push_back(p);
  }
  ASSERT_TRUE(store_->WriteFramePoses(seq_.id, ToFramePoses(tracked)).ok());
  auto all = ExportPoseTrack(*store_, seq_, PoseSelection::kAll);
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->frames.size(), 100u);
  EXPECT_EQ(all->camera.width, 320);
  EXPECT_DOUBLE_EQ(all->fps, 50);
  EXPECT_EQ(all->frames[25].extra["source"], "imported");
  EXPECT_EQ(all->frames[25].extra["keyframe"], true);
  EXPECT_EQ(all->frames[25].extra["phase"], "vascular_dissection");
  EXPECT_TRUE(all->frames[25].cam_from_twin.IsApprox(track_.frames[1].cam_from_twin, 1e-12, 1e-12));
  EXPECT_EQ(all->frames[26].extra["source"], "tracked_forward");
  EXPECT_EQ(all->frames[60].extra["source"], "fused");
  EXPECT_EQ(all->frames[60].extra["quality"]["inliers"], 60);
  EXPECT_NEAR(all->frames[60].extra["quality"]["reprojection_px"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(all->frames[60].extra["quality"]["confidence"].get<double>(), 0.8, 1e-12);
  EXPECT_FALSE(all->frames[60].extra["quality"].contains("disagreement_mm"));
  auto keys = ExportPoseTrack(*store_, seq_, PoseSelection::kKeyframes);
  ASSERT_EQ(keys->frames.size(), 4u);
  auto only_tracked = ExportPoseTrack(*store_, seq_, PoseSelection::kTracked);
  ASSERT_EQ(only_tracked->frames.size(), 100u);
  EXPECT_EQ(only_tracked->frames[25].extra["source"], "tracked_forward");
  // The export is valid pose-track JSON that reads back.
  auto parsed = ParsePoseTrack(PoseTrackToJson(*all));
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  EXPECT_EQ(parsed->frames.size(), 100u);
  auto summary = DescribeProjectJson(*store_);
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ((*summary)["sequences"][0]["keyframes"], 4);
  EXPECT_EQ((*summary)["sequences"][0]["tracked_frames"], 100);
  EXPECT_EQ((*summary)["sequences"][0]["poses_by_source"]["tracked_forward"], 50);
}

TEST_F(PoseExchangeTest, ExportNeedsIntrinsics) {
  SequenceRecord bare;
  bare.video_path = "w.mp4";
  auto seq = store_->GetSequence(*store_->AddSequence(bare));
  auto track = ExportPoseTrack(*store_, *seq, PoseSelection::kAll);
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.status().message().find("intrinsics"), std::string::npos);
}

}  // namespace
}  // namespace twinlabel
