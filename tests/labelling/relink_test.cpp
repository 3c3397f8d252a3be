// Relinking moved files (issue 19, item 4): stored in the project, audited, undoable, honoured by
// LoadSequenceContext; a file that is missing or not the same recording / calibration / twin is refused.
#include "labelling/relink.h"

#include <gtest/gtest.h>

#include <opencv2/core/persistence.hpp>

#include "assets/synth_writer.h"
#include "labelling/sequence_context.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

class RelinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    project_ = std::make_unique<testing::SynthProject>(testing::MakeSynthProject(
        std::string("relink_") + ::testing::UnitTest::GetInstance()->current_test_info()->name(), 12, 96, 64));
    history_ = std::make_unique<UndoStack>(*project_->store);
    fs::create_directories(project_->dir / "moved");
  }
  void TearDown() override {
    history_.reset();
    fs::remove_all(project_->dir);
  }
  SequenceRecord Stored() const { return *project_->store->GetSequence(project_->sequence.id); }
  std::string LastAuditAction() const {
    auto audit = project_->store->ReadAudit();
    return audit.ok() && !audit->empty() ? audit->back().action : "";
  }
  // A synthetic video of `frames` frames and `width` x `height` elsewhere; returns its path.
  std::string OtherVideo(const std::string& name, int frames, int width, int height) const {
    SynthSceneOptions so;
    so.num_frames = frames;
    so.width = width;
    so.height = height;
    so.seed = 5;
    auto written = WriteSynthScene((project_->dir / name).string(), MakeSynthScene(so));
    if (!written.ok()) throw std::runtime_error(written.status().message());
    return written->video_path;
  }
  std::unique_ptr<testing::SynthProject> project_;
  std::unique_ptr<UndoStack> history_;
};

TEST_F(RelinkTest, MovedVideoIsStoredAuditedUndoableAndUsedOnReopen) {
  const std::string old_video = project_->store->ResolvePath(project_->sequence.video_path);
  const fs::path moved = project_->dir / "moved/video.mp4";
  fs::rename(old_video, moved);
  auto broken = LoadSequenceContext(*project_->store, Stored(), true);
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("relink"), std::string::npos);

  auto plan = RelinkSequence(*project_->store, *history_, project_->sequence.id, RelinkTarget::kVideo, moved.string());
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(LastAuditAction(), "relink_sequence_video");
  EXPECT_EQ(project_->store->ResolvePath(Stored().video_path), fs::absolute(moved).lexically_normal().string());
  auto ctx = LoadSequenceContext(*project_->store, Stored(), true);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  EXPECT_EQ(ctx->video->info().frame_count, 12);

  ASSERT_TRUE(history_->Undo().ok());
  EXPECT_EQ(project_->store->ResolvePath(Stored().video_path), old_video);
  ASSERT_TRUE(history_->Redo().ok());
  // Kept in the project file: a fresh open (any other command) uses the new path.
  const std::string project_path = (project_->dir / "project.twinlabel").string();
  history_.reset();
  project_->store.reset();
  auto reopened = ProjectStore::Open(project_path, OpenMode::kReadOnly);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  auto seq = (*reopened)->GetSequence(project_->sequence.id);
  ASSERT_TRUE(seq.ok());
  EXPECT_TRUE(LoadSequenceContext(**reopened, *seq, true).ok());
}

TEST_F(RelinkTest, MissingOrDifferentVideoIsRefusedSayingWhy) {
  const std::string before = Stored().video_path;
  auto missing = RelinkSequence(*project_->store, *history_, project_->sequence.id, RelinkTarget::kVideo,
                                (project_->dir / "nowhere.mp4").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("does not exist"), std::string::npos) << missing.status().message();

  const std::string shorter = OtherVideo("short", 8, 96, 64);
  auto cut = RelinkSequence(*project_->store, *history_, project_->sequence.id, RelinkTarget::kVideo, shorter);
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.status().message().find("8 frames"), std::string::npos) << cut.status().message();
  EXPECT_NE(cut.status().message().find("--force"), std::string::npos) << cut.status().message();
  EXPECT_EQ(Stored().video_path, before);
  EXPECT_EQ(history_->NumUndoSteps(), 0u);

  const std::string larger = OtherVideo("large", 12, 128, 64);
  auto size = RelinkSequence(*project_->store, *history_, project_->sequence.id, RelinkTarget::kVideo, larger,
                             /*force=*/true);
  ASSERT_FALSE(size.ok());
  EXPECT_NE(size.status().message().find("128x64"), std::string::npos) << size.status().message();
  EXPECT_EQ(Stored().video_path, before);

  auto forced = RelinkSequence(*project_->store, *history_, project_->sequence.id, RelinkTarget::kVideo, shorter,
                               /*force=*/true);
  ASSERT_TRUE(forced.ok()) << forced.status().message();
  ASSERT_EQ(forced->warnings.size(), 1u);
  EXPECT_NE(forced->warnings[0].find("--force"), std::string::npos);
  EXPECT_NE(Stored().video_path, before);
}

TEST_F(RelinkTest, CalibrationMustKeepItsIntrinsicsUnlessForced) {
  const SequenceRecord seq = Stored();
  const fs::path moved = project_->dir / "moved/calib.yaml";
  fs::copy_file(project_->store->ResolvePath(seq.calibration_path), moved);
  auto same = RelinkSequence(*project_->store, *history_, seq.id, RelinkTarget::kCalibration, moved.string());
  ASSERT_TRUE(same.ok()) << same.status().message();
  EXPECT_EQ(LastAuditAction(), "set_sequence_calibration");
  EXPECT_EQ(project_->store->ResolvePath(Stored().calibration_path), moved.string());
  EXPECT_DOUBLE_EQ(Stored().fx, seq.fx);

  const fs::path other = project_->dir / "moved/other.yaml";
  {
    cv::FileStorage fsw(other.string(), cv::FileStorage::WRITE);
    fsw << "camera_matrix" << (cv::Mat_<double>(3, 3) << 2 * seq.fx, 0, seq.cx, 0, 2 * seq.fy, seq.cy, 0, 0, 1);
    fsw << "distortion_coefficients" << cv::Mat::zeros(1, 5, CV_64F);
    fsw << "image_width" << seq.width << "image_height" << seq.height;
  }
  auto differs = RelinkSequence(*project_->store, *history_, seq.id, RelinkTarget::kCalibration, other.string());
  ASSERT_FALSE(differs.ok());
  EXPECT_NE(differs.status().message().find("calib set"), std::string::npos) << differs.status().message();
  EXPECT_DOUBLE_EQ(Stored().fx, seq.fx);
  auto forced = RelinkSequence(*project_->store, *history_, seq.id, RelinkTarget::kCalibration, other.string(), true);
  ASSERT_TRUE(forced.ok()) << forced.status().message();
  EXPECT_DOUBLE_EQ(Stored().fx, 2 * seq.fx);
  ASSERT_TRUE(history_->Undo().ok());
  EXPECT_DOUBLE_EQ(Stored().fx, seq.fx);
  EXPECT_EQ(project_->store->ResolvePath(Stored().calibration_path), moved.string());
}

TEST_F(RelinkTest, TwinRelinkKeepsStructuresAndIsUndoable) {
  const SequenceRecord seq = Stored();
  auto record = project_->store->GetTwin(seq.twin_id);
  ASSERT_TRUE(record.ok());
  const std::string old_twin = project_->store->ResolvePath(record->description_path);
  const fs::path old_dir = fs::path(old_twin).parent_path();
  const fs::path new_dir = project_->dir / "moved/twin";
  fs::rename(old_dir, new_dir);
  ASSERT_FALSE(LoadSequenceContext(*project_->store, seq, false).ok());
  const fs::path new_twin = new_dir / fs::path(old_twin).filename();
  auto plan = RelinkSequence(*project_->store, *history_, seq.id, RelinkTarget::kTwin, new_twin.string());
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(LastAuditAction(), "relink_twin");
  auto ctx = LoadSequenceContext(*project_->store, seq, false);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  EXPECT_EQ(ctx->twin.structures.size(), record->structures.size());
  // One mesh file is a twin of one structure named after it: not the stored structures.
  ASSERT_GE(record->structures.size(), 2u) << "the synthetic twin has several structures";
  fs::path one_mesh;
  for (const auto& e : fs::directory_iterator(new_dir))
    if (e.path().extension() == ".ply") one_mesh = e.path();
  ASSERT_FALSE(one_mesh.empty());
  auto differs = RelinkSequence(*project_->store, *history_, seq.id, RelinkTarget::kTwin, one_mesh.string());
  ASSERT_FALSE(differs.ok());
  EXPECT_NE(differs.status().message().find("structures"), std::string::npos) << differs.status().message();
  ASSERT_TRUE(history_->Undo().ok());
  auto undone = project_->store->GetTwin(seq.twin_id);
  ASSERT_TRUE(undone.ok());
  EXPECT_EQ(project_->store->ResolvePath(undone->description_path), old_twin);
}

}  // namespace
}  // namespace twinlabel
