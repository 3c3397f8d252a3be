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

// Issue 19: interpolated poses, poses under the confidence floor and frames in tracking gaps are left out by
// default, each range with its reason; content flags name a frame's reason before the pose rules.
TEST_F(ExportSelectionTest, FramesWithoutTrackingEvidenceAreLeftOutWithTheirReasons) {
  std::vector<FramePose> rewrite;
  for (int64_t f = 10; f <= 19; ++f) {  // a bridged span (interpolated, confidence 0.1)
    FramePose p{f, Rigid3::Identity(), PoseSource::kInterpolated, {}};
    p.quality.confidence = 0.1;
    rewrite.push_back(p);
  }
  for (int64_t f = 30; f <= 32; ++f) {  // tracked but unsure
    FramePose p{f, Rigid3::Identity(), PoseSource::kFused, {}};
    p.quality.confidence = 0.15;
    rewrite.push_back(p);
  }
  FramePose sure{33, Rigid3::Identity(), PoseSource::kFused, {}};
  sure.quality.confidence = 0.9;
  rewrite.push_back(sure);
  ASSERT_TRUE(store_->WriteFramePoses(sequence_.id, rewrite).ok());
  ASSERT_TRUE(store_->DeleteFramePoses(sequence_.id, 80, 84, PoseSource::kFused).ok());  // gap without poses
  ASSERT_TRUE(store_->ReplaceTrackGaps(sequence_.id, 0, 99, {{80, 89, "no_content"}}).ok());
  AnomalyRecord black;
  black.type = "black_frames";
  black.first = 15;
  black.last = 16;
  black.severity = 1;
  ASSERT_TRUE(store_->ReplaceAnomalies(sequence_.id, {black}).ok());

  auto selection = SelectExportFrames(*store_, sequence_, ExportFilter());
  ASSERT_TRUE(selection.ok()) << selection.status().message();
  const ExportExclusions& ex = selection->exclusions;
  EXPECT_EQ(ex.frames_considered, 100);
  EXPECT_EQ(ex.frames_selected, 100 - 10 - 3 - 10);
  EXPECT_EQ(static_cast<int64_t>(selection->frames.size()), ex.frames_selected);
  const std::map<std::string, int64_t> want_counts = {
      {"flag:black_frames", 2}, {"interpolated", 8}, {"low_confidence", 3}, {"tracking_gap", 10}};
  EXPECT_EQ(ex.counts, want_counts);
  std::vector<std::tuple<int64_t, int64_t, std::string, std::string>> ranges;
  for (const ExcludedRange& r : ex.ranges) ranges.emplace_back(r.first, r.last, r.reason, r.detail);
  const std::vector<std::tuple<int64_t, int64_t, std::string, std::string>> want_ranges = {
      {10, 14, "interpolated", ""}, {15, 16, "flag:black_frames", ""}, {17, 19, "interpolated", ""},
      {30, 32, "low_confidence", ""}, {80, 89, "tracking_gap", "no_content"}};
  EXPECT_EQ(ranges, want_ranges);
  EXPECT_EQ(selection->excluded_flagged, 2);

  // Opting back in; a tracking gap stays out (frames 85-89 still hold poses of an older track).
  ExportFilter all;
  all.include_flagged = true;
  all.include_interpolated = true;
  all.min_confidence = 0;
  auto everything = SelectExportFrames(*store_, sequence_, all);
  ASSERT_TRUE(everything.ok());
  EXPECT_EQ(everything->exclusions.counts, (std::map<std::string, int64_t>{{"tracking_gap", 10}}));
  ExportFilter lower;
  lower.min_confidence = 0.1;
  EXPECT_EQ(SelectExportFrames(*store_, sequence_, lower)->exclusions.counts.count("low_confidence"), 0u);
  lower.min_confidence = 1.5;
  EXPECT_FALSE(SelectExportFrames(*store_, sequence_, lower).ok());

  const nlohmann::json doc = ExclusionsJson({ex}, ExportFilter());
  EXPECT_EQ(doc["frames_excluded"], 23);
  EXPECT_EQ(doc["counts"]["interpolated"], 8);
  EXPECT_EQ(doc["sequences"][0]["ranges"][4]["detail"], "no_content");
  EXPECT_EQ(doc["rules"]["min_confidence"], 0.2);
  EXPECT_FALSE(doc["sequences"][0]["content_checked"].get<bool>());
}

}  // namespace
}  // namespace twinlabel
