// Keyframe proposals in the project (schema v6): stored pending, refused with clear messages, accepted as an
// undoable keyframe write with the right provenance (one undo step with the proposal's state), rejected, and
// migrated from a v5 file.
#include <gtest/gtest.h>

#include "labelling/proposal_commands.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RawExec;
using testing_util::TempDir;

int64_t AddSequence(ProjectStore& store) {
  SequenceRecord s;
  s.name = "s";
  s.video_path = "s.mp4";
  s.frame_count = 50;
  s.width = 64;
  s.height = 48;
  auto id = store.AddSequence(s);
  EXPECT_TRUE(id.ok()) << id.status().message();
  return *id;
}

KeyframeProposalRecord Proposal(int64_t seq, int64_t frame, const std::string& start, const std::string& grade) {
  KeyframeProposalRecord p;
  p.sequence_id = seq;
  p.frame = frame;
  p.cam_from_twin = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 100 + frame));
  p.start = start;
  p.grade = grade;
  p.figures = {{"edge_rms_px", 1.1}};
  p.reasons = {"edge RMS 1.1 px"};
  return p;
}

TEST(KeyframeProposals, AcceptIsOneUndoableStepWithProvenanceAndRejectIsUndoable) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok()) << store.status().message();
  const int64_t seq = AddSequence(**store);
  auto ids = (*store)->AddKeyframeProposals({Proposal(seq, 10, "learned", "high"), Proposal(seq, 20, "tracked", "review"),
                                            Proposal(seq, 30, "tracked", "high")});
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  ASSERT_EQ(ids->size(), 3u);
  EXPECT_FALSE((*store)->AddKeyframeProposals({Proposal(seq, 60, "learned", "high")}).ok());  // beyond the sequence
  EXPECT_FALSE((*store)->AddKeyframeProposals({Proposal(seq, 5, "learned", "great")}).ok());
  EXPECT_EQ((*store)->ListKeyframeProposals(seq, ProposalState::kPending)->size(), 3u);  // nothing of the refusals
  EXPECT_TRUE((*store)->ListKeyframes(seq)->empty());

  UndoStack undo(**store);
  ASSERT_TRUE(AcceptProposal(**store, undo, (*ids)[0]).ok());
  auto k = (*store)->GetKeyframe(seq, 10);
  ASSERT_TRUE(k.ok() && k->has_value());
  EXPECT_EQ((*k)->source, PoseSource::kRegisteredLearned);
  EXPECT_NEAR((*k)->cam_from_twin.translation.z(), 110, 1e-9);
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[0]))->state, ProposalState::kAccepted);
  EXPECT_FALSE(AcceptProposal(**store, undo, (*ids)[0]).ok());  // already accepted
  ASSERT_TRUE(undo.Undo().ok());  // one step: the keyframe and the proposal's state
  EXPECT_FALSE((*store)->GetKeyframe(seq, 10)->has_value());
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[0]))->state, ProposalState::kPending);

  // Adjusted before accepting: the expert's pose, provenance manual.
  const Rigid3 moved(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 123));
  ASSERT_TRUE(AcceptProposal(**store, undo, (*ids)[1], moved).ok());
  EXPECT_EQ((*(*store)->GetKeyframe(seq, 20))->source, PoseSource::kManual);
  EXPECT_NEAR((*(*store)->GetKeyframe(seq, 20))->cam_from_twin.translation.z(), 123, 1e-9);

  ASSERT_TRUE(RejectProposal(**store, undo, (*ids)[2], "off").ok());
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[2]))->state, ProposalState::kRejected);
  EXPECT_FALSE((*store)->GetKeyframe(seq, 30)->has_value());
  ASSERT_TRUE(undo.Undo().ok());
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[2]))->state, ProposalState::kPending);

  // The batch of the high grade takes the two pending high ones (frame 10 again, frame 30), one undo step.
  auto batch = AcceptProposalsOfGrade(**store, undo, seq, "high");
  ASSERT_TRUE(batch.ok()) << batch.status().message();
  EXPECT_EQ(batch->size(), 2u);
  EXPECT_EQ((*store)->ListKeyframes(seq)->size(), 3u);
  EXPECT_EQ((*(*store)->GetKeyframe(seq, 30))->source, PoseSource::kRegisteredIcp);
  ASSERT_TRUE(undo.Undo().ok());
  EXPECT_EQ((*store)->ListKeyframes(seq)->size(), 1u);

  // A new proposal of a frame supersedes the pending one there.
  auto again = (*store)->AddKeyframeProposals({Proposal(seq, 30, "learned", "review")});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[2]))->state, ProposalState::kRejected);
  EXPECT_EQ((*(*store)->GetKeyframeProposal((*ids)[2]))->note, "superseded");
}

TEST(KeyframeProposals, Version5ProjectsMigrate) {
  TempDir dir;
  const std::string path = dir.File("old.twinlabel");
  int64_t seq = 0;
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok());
    seq = AddSequence(**store);
  }
  EXPECT_EQ(ProjectStore::SchemaVersion(), 6);
  RawExec(path, "PRAGMA journal_mode = DELETE; DROP INDEX keyframe_proposals_by_frame; DROP TABLE keyframe_proposals; "
                "PRAGMA user_version = 5;");
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_TRUE(std::filesystem::exists(path + ".v5.bak"));
  EXPECT_TRUE((*store)->AddKeyframeProposals({Proposal(seq, 3, "tracked", "review")}).ok());
  EXPECT_EQ((*store)->ListKeyframeProposals()->size(), 1u);
}

}  // namespace
}  // namespace twinlabel
