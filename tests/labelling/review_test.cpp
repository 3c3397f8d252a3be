// The review queue (order, filter, next/previous flag) and the undoable review of a flag.
#include <gtest/gtest.h>

#include "labelling/review_commands.h"
#include "labelling/review_queue.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::TempDir;

AnomalyRecord Flag(int64_t id, const std::string& type, int64_t first, int64_t last, double severity,
                   ReviewState review = ReviewState::kOpen) {
  AnomalyRecord a;
  a.id = id;
  a.type = type;
  a.first = first;
  a.last = last;
  a.severity = severity;
  a.review = review;
  return a;
}

TEST(ReviewQueue, SortedByFrameThenSeverityAndFiltered) {
  const std::vector<AnomalyRecord> flags = {
      Flag(1, "gap", 300, 310, 2.0), Flag(2, "abrupt_translation", 100, 100, 1.5),
      Flag(3, "weak_tracking", 100, 104, 4.0), Flag(4, "keyframe_mismatch", 50, 50, 3.0, ReviewState::kAccepted)};
  const auto open = ReviewQueue(flags);
  ASSERT_EQ(open.size(), 3u);
  EXPECT_EQ(open[0].id, 3);  // frame 100, the more severe first
  EXPECT_EQ(open[1].id, 2);
  EXPECT_EQ(open[2].id, 1);
  ReviewFilter all;
  all.open_only = false;
  EXPECT_EQ(ReviewQueue(flags, all).front().id, 4);
  ReviewFilter severe;
  severe.min_severity = 2.5;
  const auto strong = ReviewQueue(flags, severe);
  ASSERT_EQ(strong.size(), 1u);
  EXPECT_EQ(strong[0].id, 3);

  // Walking: forward from frame 0 visits 100, then 300, then wraps; a flag at the current frame is skipped.
  EXPECT_EQ(NextFlag(open, 0, true)->first, 100);
  EXPECT_EQ(NextFlag(open, 100, true)->first, 300);
  EXPECT_EQ(NextFlag(open, 300, true)->first, 100);
  EXPECT_EQ(NextFlag(open, 300, false)->first, 100);
  EXPECT_EQ(NextFlag(open, 100, false)->first, 300);  // wraps backwards
  EXPECT_FALSE(NextFlag({}, 10, true).has_value());
  EXPECT_EQ(FlagsAt(open, 102).size(), 1u);
  EXPECT_EQ(FlagsAt(open, 305).front().id, 1);
  EXPECT_TRUE(FlagsAt(open, 200).empty());
}

TEST(ReviewAnomalyCommand, ReviewIsStoredUndoneAndRedone) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok());
  SequenceRecord s;
  s.video_path = "v.mp4";
  s.frame_count = 500;
  const int64_t seq = *(*store)->AddSequence(s);
  auto ids = (*store)->ReplaceAnomalies(seq, {Flag(0, "abrupt_rotation", 120, 121, 3.0)});
  ASSERT_TRUE(ids.ok());
  const int64_t id = ids->front();
  auto state = [&]() {
    auto flags = (*store)->ListAnomalies(seq);
    EXPECT_TRUE(flags.ok());
    return std::make_pair(flags->front().review, flags->front().note);
  };
  UndoStack history(**store);
  ASSERT_TRUE(history.Apply(MakeReviewAnomaly(seq, id, ReviewState::kExcluded, "instrument in front")).ok());
  EXPECT_EQ(state().first, ReviewState::kExcluded);
  EXPECT_EQ(state().second, "instrument in front");
  EXPECT_EQ(history.UndoLabel(), "Mark abrupt_rotation at 120 excluded");
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_EQ(state().first, ReviewState::kOpen);
  EXPECT_EQ(state().second, "");
  ASSERT_TRUE(history.Redo().ok());
  EXPECT_EQ(state().first, ReviewState::kExcluded);

  // A flag that no longer exists: a clear error and nothing on the undo stack.
  const size_t steps = history.NumUndoSteps();
  const Status missing = history.Apply(MakeReviewAnomaly(seq, id + 100, ReviewState::kAccepted));
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("no longer"), std::string::npos) << missing.message();
  EXPECT_EQ(history.NumUndoSteps(), steps);
}

}  // namespace
}  // namespace twinlabel
