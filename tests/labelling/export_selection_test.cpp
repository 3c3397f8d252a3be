// Which frames an export takes: keyframes win, stride/range thinning, surgical-phase filter (a frame's phase is
// that of the last keyframe at or before it), open and excluded flags.
#include "labelling/export_selection.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::TempDir;

class ExportSelectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = ProjectStore::Create(dir_.File("p.twinlabel"));
    ASSERT_TRUE(store.ok());
    store_ = std::move(*store);
    SequenceRecord s;
    s.video_path = "v.mp4";
    s.frame_count = 100;
    sequence_.id = *store_->AddSequence(s);
    sequence_ = *store_->GetSequence(sequence_.id);
    std::mt19937 rng(4);
    std::vector<FramePose> poses;
    for (int64_t f = 0; f < 100; ++f) {
      FramePose p;
      p.frame = f;
      p.cam_from_twin = RandomPose(rng);
      p.source = PoseSource::kFused;
      poses.push_back(p);
    }
    ASSERT_TRUE(store_->WriteFramePoses(sequence_.id, poses).ok());
    // Keyframes 0 (exposure), 40 (dissection) and 70 (resection) set the phase of the frames after them.
    Key(0, SurgicalPhase::kKidneyExposure);
    Key(40, SurgicalPhase::kVascularDissection);
    Key(70, SurgicalPhase::kTumourResection);
  }
  void Key(int64_t frame, SurgicalPhase phase) {
    KeyframeRecord k;
    k.sequence_id = sequence_.id;
    k.frame = frame;
    k.cam_from_twin = Rigid3::Identity();
    k.phase = phase;
    ASSERT_TRUE(store_->PutKeyframe(k).ok());
  }
  std::vector<int64_t> Frames(const ExportFilter& filter) {
    auto selection = SelectExportFrames(*store_, sequence_, filter);
    EXPECT_TRUE(selection.ok()) << selection.status().message();
    std::vector<int64_t> out;
    if (selection.ok())
      for (const ExportFrame& f : selection->frames) out.push_back(f.frame);
    return out;
  }

  TempDir dir_;
  std::unique_ptr<ProjectStore> store_;
  SequenceRecord sequence_;
};

TEST_F(ExportSelectionTest, PhasesStrideAndRange) {
  EXPECT_EQ(Frames(ExportFilter()).size(), 100u);
  ExportFilter dissection;
  dissection.phases = {SurgicalPhase::kVascularDissection};
  const auto d = Frames(dissection);
  ASSERT_EQ(d.size(), 30u);  // 40..69
  EXPECT_EQ(d.front(), 40);
  EXPECT_EQ(d.back(), 69);
  ExportFilter two;
  two.phases = {SurgicalPhase::kKidneyExposure, SurgicalPhase::kTumourResection};
  two.stride = 10;
  EXPECT_EQ(Frames(two), (std::vector<int64_t>{0, 10, 20, 30, 70, 80, 90}));
  ExportFilter range;
  range.first = 35;
  range.last = 45;
  range.stride = 5;
  EXPECT_EQ(Frames(range), (std::vector<int64_t>{35, 40, 45}));
  ExportFilter none;
  none.phases = {SurgicalPhase::kReconstruction};
  EXPECT_TRUE(Frames(none).empty());

  // The keyframe's pose wins over the computed one, and carries its phase.
  auto selection = SelectExportFrames(*store_, sequence_, dissection);
  ASSERT_TRUE(selection.ok());
  EXPECT_TRUE(selection->frames.front().is_keyframe);
  EXPECT_TRUE(selection->frames.front().cam_from_twin.IsApprox(Rigid3::Identity(), 1e-12, 1e-12));
  EXPECT_EQ(selection->frames.back().phase, SurgicalPhase::kVascularDissection);
}

TEST_F(ExportSelectionTest, OpenFlagsDropFramesUnlessIncludedAndExcludedRangesAlwaysDrop) {
  AnomalyRecord open;
  open.type = "abrupt_translation";
  open.first = 10;
  open.last = 14;
  open.severity = 2;
  AnomalyRecord excluded = open;
  excluded.first = 50;
  excluded.last = 51;
  auto ids = store_->ReplaceAnomalies(sequence_.id, {open, excluded});
  ASSERT_TRUE(ids.ok());
  ASSERT_TRUE(store_->ReviewAnomaly((*ids)[1], ReviewState::kExcluded, "tool").ok());
  auto selection = SelectExportFrames(*store_, sequence_, ExportFilter());
  ASSERT_TRUE(selection.ok());
  EXPECT_EQ(selection->frames.size(), 93u);
  EXPECT_EQ(selection->excluded_flagged, 5);
  EXPECT_EQ(selection->excluded_review, 2);
  ExportFilter include;
  include.include_flagged = true;
  EXPECT_EQ(Frames(include).size(), 98u);
}

}  // namespace
}  // namespace twinlabel
