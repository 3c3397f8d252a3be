// `twinlabel propose` as a workstation task (session/propose_task.h): the command's code runs in the background on
// its own connection, stores pending proposals near the truth, says what it proposed by grade, and refuses an empty
// selection or a second run while one is going.
#include "session/propose_task.h"

#include <gtest/gtest.h>

#include <chrono>

#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

TEST(ProposeTask, ProposesInTheBackgroundAsTheCommandDoes) {
  // GT keyframes at 0, 6, 12 and GT per-frame poses (the tracked starts) on a 13-frame scene.
  testing::SynthProject p = testing::MakeSynthProject("session_propose", 13, 320, 256, 6);
  const std::string project = p.store->path();
  const int64_t sequence = p.sequence.id;
  p.store.reset();
  TaskManager tasks;
  EXPECT_FALSE(StartProposeTask(tasks, project, sequence, {}, {}).ok()) << "an empty selection must be refused";
  ProposalFrameSelection selection;
  selection.frames = {3, 9};
  bool followed_up = false;
  StatusOr<TaskHandle> task =
      StartProposeTask(tasks, project, sequence, selection, {}, [&followed_up] { followed_up = true; });
  ASSERT_TRUE(task.ok()) << task.status().message();
  StatusOr<TaskHandle> second = StartProposeTask(tasks, project, sequence, selection, {});
  if (tasks.Running(kProposeTask)) {
    EXPECT_FALSE(second.ok()) << "a second run while one is going";
  }
  ASSERT_TRUE(tasks.Wait(task->id, std::chrono::minutes(3)));
  TaskInfo info;
  for (const TaskInfo& t : tasks.RunFollowUps())
    if (t.id == task->id) info = t;
  ASSERT_EQ(info.state, JobState::kDone) << info.message;
  EXPECT_TRUE(followed_up);
  EXPECT_NE(info.message.find("2 proposed ("), std::string::npos) << info.message;
  std::printf("[ propose task ] %s, %.1f s\n", info.message.c_str(), info.wall_s);

  auto store = ProjectStore::Open(project, OpenMode::kReadOnly);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto pending = (*store)->ListKeyframeProposals(sequence, ProposalState::kPending);
  ASSERT_TRUE(pending.ok()) << pending.status().message();
  ASSERT_EQ(pending->size(), 2u);
  for (const KeyframeProposalRecord& r : *pending) {
    const Rigid3& truth = p.gt.frames.at(static_cast<size_t>(r.frame)).cam_from_twin;
    EXPECT_LT(TranslationDistance(r.cam_from_twin, truth), 3.0) << "frame " << r.frame;
  }
}

// The workstation's Propose with the Learned tab's model (ui/proposals_panel.cpp passes its path as --model does):
// the network's predictions are starts of the chain, and without tracked starts every proposal starts from them.
TEST(ProposeTask, StartsFromTheModelsPredictionsWhenGivenOne) {
  testing::SynthProject p = testing::MakeSynthProject("session_propose_model", 13, 320, 256, 6);
  const std::string project = p.store->path();
  const int64_t sequence = p.sequence.id;
  p.store.reset();
  TaskManager tasks;
  ProposalFrameSelection selection;
  selection.frames = {3, 9};
  ProposeOptions options;
  options.model_path = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.onnx";
  options.use_tracked = false;
  options.neighbour_frames = 0;  // (frame 3's proposal would be a start of frame 9's: ProposeCli.AFarStart...)
  StatusOr<TaskHandle> task = StartProposeTask(tasks, project, sequence, selection, options);
  ASSERT_TRUE(task.ok()) << task.status().message();
  ASSERT_TRUE(tasks.Wait(task->id, std::chrono::minutes(3)));
  TaskInfo info;
  for (const TaskInfo& t : tasks.RunFollowUps())
    if (t.id == task->id) info = t;
  ASSERT_EQ(info.state, JobState::kDone) << info.message;
  std::printf("[ propose task, model ] %s, %.1f s\n", info.message.c_str(), info.wall_s);
  auto store = ProjectStore::Open(project, OpenMode::kReadOnly);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto pending = (*store)->ListKeyframeProposals(sequence, ProposalState::kPending);
  ASSERT_TRUE(pending.ok()) << pending.status().message();
  ASSERT_FALSE(pending->empty()) << info.message;
  for (const KeyframeProposalRecord& r : *pending) EXPECT_EQ(r.start, "learned") << "frame " << r.frame;

  options.model_path = std::string(TWINLABEL_SOURCE_DIR) + "/no/such/model.onnx";
  StatusOr<TaskHandle> missing = StartProposeTask(tasks, project, sequence, selection, options);
  std::string why = missing.ok() ? "" : missing.status().message();  // refused at once, or the task fails
  if (missing.ok()) {
    ASSERT_TRUE(tasks.Wait(missing->id, std::chrono::minutes(1)));
    TaskInfo failed;
    for (const TaskInfo& t : tasks.RunFollowUps())
      if (t.id == missing->id) failed = t;
    EXPECT_EQ(failed.state, JobState::kFailed) << "a model that is not there must fail the task, saying so";
    why = failed.message;
  }
  EXPECT_NE(why.find("model.onnx"), std::string::npos) << why;
  auto after = (*store)->ListKeyframeProposals(sequence, ProposalState::kPending);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->size(), pending->size()) << "a failed run must not touch the pending proposals";
}

}  // namespace
}  // namespace twinlabel
