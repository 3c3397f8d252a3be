#include "labelling/undo_stack.h"

#include <gtest/gtest.h>

#include <random>

#include "labelling/edit_commands.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::TempDir;

class UndoStackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = ProjectStore::Create(dir_.File("p.twinlabel"));
    ASSERT_TRUE(store.ok()) << store.status().message();
    store_ = std::move(*store);
    store_->set_author("ann");
    SequenceRecord s;
    s.video_path = "v.mp4";
    s.frame_count = 1000;
    seq_ = *store_->AddSequence(s);
    stack_ = std::make_unique<UndoStack>(*store_);
  }

  std::optional<KeyframeRecord> Key(int64_t frame) { return *store_->GetKeyframe(seq_, frame); }

  TempDir dir_;
  std::unique_ptr<ProjectStore> store_;
  std::unique_ptr<UndoStack> stack_;
  int64_t seq_ = 0;
  std::mt19937 rng_{11};
};

TEST_F(UndoStackTest, SetUndoRedoIsWrittenToTheStoreImmediately) {
  const Rigid3 pose = RandomPose(rng_);
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 100, pose)).ok());
  // Autosave: a second connection sees the keyframe at once.
  auto other = ProjectStore::Open(store_->path(), OpenMode::kReadOnly);
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE((*other)->GetKeyframe(seq_, 100)->has_value());
  EXPECT_TRUE((*(*other)->GetKeyframe(seq_, 100))->cam_from_twin.IsApprox(pose, 1e-12, 1e-12));
  EXPECT_EQ(stack_->UndoLabel(), "Set keyframe 100");
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_FALSE((*other)->GetKeyframe(seq_, 100)->has_value());
  EXPECT_FALSE(stack_->CanUndo());
  EXPECT_EQ(stack_->RedoLabel(), "Set keyframe 100");
  ASSERT_TRUE(stack_->Redo().ok());
  ASSERT_TRUE(Key(100).has_value());
  EXPECT_TRUE(Key(100)->cam_from_twin.IsApprox(pose, 1e-12, 1e-12));
  EXPECT_EQ(Key(100)->author, "ann");
  auto audit = store_->ReadAudit();
  ASSERT_GE(audit->size(), 3u);
  EXPECT_EQ((*audit)[audit->size() - 3].action, "set_keyframe");
  EXPECT_EQ((*audit)[audit->size() - 2].action, "undo:set_keyframe");
  EXPECT_EQ((*audit)[audit->size() - 1].action, "redo:set_keyframe");
  EXPECT_FALSE(stack_->Redo().ok());  // nothing left to redo
}

TEST_F(UndoStackTest, HistoryListsStepsInOrder) {
  for (int64_t f : {10, 20, 30}) ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, f, RandomPose(rng_))).ok());
  EXPECT_EQ(stack_->UndoLabels(),
            (std::vector<std::string>{"Set keyframe 10", "Set keyframe 20", "Set keyframe 30"}));
  EXPECT_TRUE(stack_->RedoLabels().empty());
  ASSERT_TRUE(stack_->Undo().ok());
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_EQ(stack_->UndoLabels(), (std::vector<std::string>{"Set keyframe 10"}));
  // Next redo first.
  EXPECT_EQ(stack_->RedoLabels(), (std::vector<std::string>{"Set keyframe 20", "Set keyframe 30"}));
  EXPECT_EQ(stack_->RedoLabel(), stack_->RedoLabels().front());
}

TEST_F(UndoStackTest, AWholeDragIsOneUndoStep) {
  const Rigid3 original = RandomPose(rng_);
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 200, original)).ok());
  stack_->BeginGroup("Drag keyframe 200");
  Rigid3 pose = original;
  for (int i = 0; i < 60; ++i) {
    pose.translation.x() += 0.5;  // every mouse move is written immediately
    ASSERT_TRUE(stack_->Apply(MakeEditKeyframePose(seq_, 200, pose)).ok());
    EXPECT_NEAR(Key(200)->cam_from_twin.translation.x(), pose.translation.x(), 1e-12);
  }
  EXPECT_FALSE(stack_->Undo().ok());  // not while the drag is open
  stack_->EndGroup();
  EXPECT_EQ(stack_->NumUndoSteps(), 2u);
  EXPECT_EQ(stack_->NumCommandsInLastStep(), 1u);  // the 60 moves merged
  EXPECT_EQ(stack_->UndoLabel(), "Drag keyframe 200");
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_TRUE(Key(200)->cam_from_twin.IsApprox(original, 1e-12, 1e-12));
  ASSERT_TRUE(stack_->Redo().ok());
  EXPECT_TRUE(Key(200)->cam_from_twin.IsApprox(pose, 1e-12, 1e-12));
  ASSERT_TRUE(stack_->Undo().ok());
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_FALSE(Key(200).has_value());
}

TEST_F(UndoStackTest, MergeIdJoinsCommandsWithoutAGroup) {
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 10, Rigid3::Identity())).ok());
  Rigid3 pose;
  for (int drag = 1; drag <= 2; ++drag) {
    for (int i = 0; i < 5; ++i) {
      pose.translation.z() = 10.0 * drag + i;
      auto edit = MakeEditKeyframePose(seq_, 10, pose);
      edit->set_merge_id(static_cast<uint64_t>(drag));
      ASSERT_TRUE(stack_->Apply(std::move(edit)).ok());
    }
  }
  EXPECT_EQ(stack_->NumUndoSteps(), 3u);  // set, drag 1, drag 2
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_NEAR(Key(10)->cam_from_twin.translation.z(), 14.0, 1e-12);  // end of drag 1
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_NEAR(Key(10)->cam_from_twin.translation.z(), 0.0, 1e-12);
}

TEST_F(UndoStackTest, GroupOfDifferentEditsUndoesTogether) {
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 30, Rigid3::Identity())).ok());
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 60, Rigid3::Identity())).ok());
  stack_->BeginGroup("Annotate");
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframeNote(seq_, 30, "tumour margin")).ok());
  stack_->BeginGroup("nested");
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframePhase(seq_, 30, SurgicalPhase::kTumourResection)).ok());
  stack_->EndGroup();
  EXPECT_TRUE(stack_->InGroup());
  ASSERT_TRUE(stack_->Apply(MakeRemoveKeyframe(seq_, 60)).ok());
  stack_->EndGroup();
  EXPECT_EQ(stack_->NumUndoSteps(), 3u);
  EXPECT_EQ(stack_->NumCommandsInLastStep(), 3u);
  EXPECT_EQ(Key(30)->note, "tumour margin");
  EXPECT_EQ(Key(30)->phase, SurgicalPhase::kTumourResection);
  EXPECT_FALSE(Key(60).has_value());
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_EQ(Key(30)->note, "");
  EXPECT_EQ(Key(30)->phase, SurgicalPhase::kNone);
  EXPECT_TRUE(Key(60).has_value());
  // An empty group leaves no step.
  stack_->BeginGroup("nothing");
  stack_->EndGroup();
  EXPECT_EQ(stack_->NumUndoSteps(), 2u);
  EXPECT_EQ(stack_->NumRedoSteps(), 1u);
}

TEST_F(UndoStackTest, FailedEditsAreNotRecordedAndNewEditsClearRedo) {
  Status s = stack_->Apply(MakeRemoveKeyframe(seq_, 5));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a keyframe"), std::string::npos);
  EXPECT_FALSE(stack_->Apply(MakeEditKeyframePose(seq_, 5, Rigid3::Identity())).ok());
  Rigid3 nan_pose;
  nan_pose.translation.x() = std::nan("");
  EXPECT_FALSE(stack_->Apply(MakeSetKeyframe(seq_, 5, nan_pose)).ok());
  EXPECT_FALSE(Key(5).has_value());
  EXPECT_EQ(stack_->NumUndoSteps(), 0u);
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 5, Rigid3::Identity())).ok());
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_EQ(stack_->NumRedoSteps(), 1u);
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 6, Rigid3::Identity())).ok());
  EXPECT_EQ(stack_->NumRedoSteps(), 0u);
  EXPECT_FALSE(Key(5).has_value());
}

// Issue 19 item 6: a group is all or nothing. ApplyGroup writes in one transaction: when its 2nd command fails,
// the 1st is rolled back with it, no audit row stays and no step is recorded.
TEST_F(UndoStackTest, AGroupWhoseSecondCommandFailsLeavesTheStoreUnchanged) {
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 10, Rigid3::Identity())).ok());
  const size_t audit_rows = store_->ReadAudit()->size();
  const size_t steps = stack_->NumUndoSteps();
  std::vector<std::unique_ptr<EditCommand>> group;
  group.push_back(MakeSetKeyframeNote(seq_, 10, "first edit"));
  group.push_back(MakeRemoveKeyframe(seq_, 99));  // not a keyframe: fails
  group.push_back(MakeSetKeyframe(seq_, 20, Rigid3::Identity()));
  const Status s = stack_->ApplyGroup("Annotate and prune", std::move(group));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a keyframe"), std::string::npos) << s.message();
  EXPECT_EQ(Key(10)->note, "");
  EXPECT_FALSE(Key(20).has_value());
  EXPECT_EQ(store_->ReadAudit()->size(), audit_rows);
  EXPECT_EQ(stack_->NumUndoSteps(), steps);

  // A good group is one step, undone and redone in one go.
  std::vector<std::unique_ptr<EditCommand>> good;
  good.push_back(MakeSetKeyframeNote(seq_, 10, "margin"));
  good.push_back(MakeSetKeyframe(seq_, 20, Rigid3::Identity()));
  ASSERT_TRUE(stack_->ApplyGroup("Annotate", std::move(good)).ok());
  EXPECT_EQ(stack_->NumUndoSteps(), steps + 1);
  EXPECT_EQ(stack_->UndoLabel(), "Annotate");
  ASSERT_TRUE(stack_->Undo().ok());
  EXPECT_EQ(Key(10)->note, "");
  EXPECT_FALSE(Key(20).has_value());
  ASSERT_TRUE(stack_->Redo().ok());
  EXPECT_EQ(Key(10)->note, "margin");
  EXPECT_TRUE(Key(20).has_value());
}

// The same inside an open BeginGroup: the failure reverts what the group had applied, later commands of the group
// are refused, and EndGroup records nothing.
TEST_F(UndoStackTest, AFailureInsideAnOpenGroupRevertsTheGroup) {
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 10, Rigid3::Identity())).ok());
  const size_t steps = stack_->NumUndoSteps();
  stack_->BeginGroup("Annotate");
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframeNote(seq_, 10, "first edit")).ok());
  EXPECT_EQ(Key(10)->note, "first edit");
  const Status failed = stack_->Apply(MakeRemoveKeyframe(seq_, 99));
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.message().find("nothing of it was kept"), std::string::npos) << failed.message();
  EXPECT_EQ(Key(10)->note, "");
  EXPECT_FALSE(stack_->Apply(MakeSetKeyframe(seq_, 30, Rigid3::Identity())).ok());
  EXPECT_FALSE(Key(30).has_value());
  stack_->EndGroup();
  EXPECT_EQ(stack_->NumUndoSteps(), steps);
  // The next group starts afresh.
  stack_->BeginGroup("Again");
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframeNote(seq_, 10, "second")).ok());
  stack_->EndGroup();
  EXPECT_EQ(stack_->NumUndoSteps(), steps + 1);
}

TEST_F(UndoStackTest, ReadOnlyStoreRefusesEdits) {
  ASSERT_TRUE(stack_->Apply(MakeSetKeyframe(seq_, 1, Rigid3::Identity())).ok());
  auto ro = ProjectStore::Open(store_->path(), OpenMode::kReadOnly);
  ASSERT_TRUE(ro.ok());
  UndoStack stack(**ro);
  Status s = stack.Apply(MakeSetKeyframeNote(seq_, 1, "x"));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("read-only"), std::string::npos) << s.message();
  EXPECT_EQ(stack.NumUndoSteps(), 0u);
  EXPECT_EQ(Key(1)->note, "");
}

TEST_F(UndoStackTest, KeepsAtMostMaxSteps) {
  UndoStack small(*store_, 3);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(small.Apply(MakeSetKeyframe(seq_, i, Rigid3::Identity())).ok());
  EXPECT_EQ(small.NumUndoSteps(), 3u);
  while (small.CanUndo()) ASSERT_TRUE(small.Undo().ok());
  EXPECT_TRUE(Key(0).has_value());
  EXPECT_TRUE(Key(1).has_value());
  EXPECT_FALSE(Key(2).has_value());
}

}  // namespace
}  // namespace twinlabel
