// The store's tracking states (schema v4): re-acquired poses and tracking gaps.
#include <gtest/gtest.h>

#include "labelling/project_store.h"
#include "store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::TempDir;

int64_t AddSequence(ProjectStore& store, int64_t frames) {
  SequenceRecord s;
  s.video_path = "video.mp4";
  s.frame_count = frames;
  auto id = store.AddSequence(s);
  EXPECT_TRUE(id.ok()) << id.status().message();
  return id.ok() ? *id : 0;
}

TEST(TrackGapsStore, ReacquiredFlagRoundTrips) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok());
  const int64_t seq = AddSequence(**store, 50);
  FramePose a, b;
  a.frame = 3;
  b.frame = 4;
  b.quality.reacquired = true;
  ASSERT_TRUE((*store)->WriteFramePoses(seq, {a, b}).ok());
  auto poses = (*store)->ReadFramePoses(seq);
  ASSERT_TRUE(poses.ok());
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_FALSE((*poses)[0].quality.reacquired);
  EXPECT_TRUE((*poses)[1].quality.reacquired);
}

TEST(TrackGapsStore, ReplaceDropsOverlappingGapsOnlyAndRefusesBadSpans) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok());
  const int64_t seq = AddSequence(**store, 100);
  ASSERT_TRUE((*store)->ReplaceTrackGaps(seq, 0, 40, {{5, 9, "no_content"}, {20, 30, "not_found"}}).ok());
  ASSERT_TRUE((*store)->ReplaceTrackGaps(seq, 60, 99, {{70, 72, "no_content"}}).ok());
  // Re-tracking 0..40 replaces its two gaps and keeps the one of 60..99.
  ASSERT_TRUE((*store)->ReplaceTrackGaps(seq, 0, 40, {{6, 8, "no_content"}}).ok());
  auto gaps = (*store)->ReadTrackGaps(seq);
  ASSERT_TRUE(gaps.ok());
  ASSERT_EQ(gaps->size(), 2u);
  EXPECT_EQ((*gaps)[0].first, 6);
  EXPECT_EQ((*gaps)[0].last, 8);
  EXPECT_EQ((*gaps)[0].reason, "no_content");
  EXPECT_EQ((*gaps)[1].first, 70);
  auto some = (*store)->ReadTrackGaps(seq, 71, 200);
  ASSERT_TRUE(some.ok());
  ASSERT_EQ(some->size(), 1u);
  // Outside the range, beyond the video, without a reason: refused, nothing changed.
  EXPECT_FALSE((*store)->ReplaceTrackGaps(seq, 0, 40, {{35, 45, "not_found"}}).ok());
  EXPECT_FALSE((*store)->ReplaceTrackGaps(seq, 90, 120, {{95, 110, "not_found"}}).ok());
  EXPECT_FALSE((*store)->ReplaceTrackGaps(seq, 0, 40, {{1, 2, ""}}).ok());
  gaps = (*store)->ReadTrackGaps(seq);
  ASSERT_TRUE(gaps.ok());
  EXPECT_EQ(gaps->size(), 2u);
}

}  // namespace
}  // namespace twinlabel
