// Time per keyframe from the audit log: openings paired with the author's keyframe writes of the same frame,
// manual and proposed apart, median and p90 per author; and the events written through the store come back.
#include "labelling/keyframe_timing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "labelling/project_store.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

AuditEntry Row(const std::string& time, const std::string& author, const std::string& action, int64_t frame) {
  AuditEntry e;
  e.time = time;
  e.author = author;
  e.action = action;
  e.target = FrameTarget(1, frame);
  return e;
}

TEST(KeyframeTiming, PairsOpeningsWithWritesPerAuthorAndKind) {
  EXPECT_NEAR(ParseAuditTime("2025-01-31T12:00:10.250Z") - ParseAuditTime("2025-01-31T11:59:00.000Z"), 70.25, 1e-6);
  EXPECT_TRUE(std::isnan(ParseAuditTime("yesterday")));
  const std::vector<AuditEntry> audit = {
      Row("2025-01-31T12:00:00.000Z", "ana", kOpenFrameAction, 10),
      Row("2025-01-31T12:00:00.000Z", "ben", kOpenFrameAction, 10),   // ben's opening: not ana's write
      Row("2025-01-31T12:10:00.000Z", "ana", "set_keyframe", 10),     // 600 s
      Row("2025-01-31T12:10:30.000Z", "ana", "set_keyframe", 10),     // no opening left: not timed
      Row("2025-01-31T12:11:00.000Z", "ana", kOpenFrameAction, 20),
      Row("2025-01-31T12:16:00.000Z", "ana", "set_keyframe", 20),     // 300 s
      Row("2025-01-31T12:20:00.000Z", "ana", kOpenProposalAction, 30),
      Row("2025-01-31T12:20:02.000Z", "ana", "accept_proposal", 30),  // 2 s
      Row("2025-01-31T12:21:00.000Z", "ana", kOpenProposalAction, 40),
      Row("2025-01-31T12:21:00.000Z", "ana", kOpenProposalAction, 40),  // opened again: the latest counts
      Row("2025-01-31T12:21:04.000Z", "ana", "accept_proposal", 40),  // 4 s
      Row("2025-01-31T12:30:00.000Z", "ana", kOpenProposalAction, 50),
      Row("2025-01-31T12:31:00.000Z", "ana", "set_keyframe", 50),     // a proposal opened, set by hand: not timed
      Row("2025-01-31T12:40:00.000Z", "ana", kOpenProposalAction, 60),
      Row("2025-01-31T12:40:01.000Z", "ana", "accept_proposal", 60),
      Row("2025-01-31T12:40:05.000Z", "ana", "undo:accept_proposal", 60),  // undone: no keyframe, no sample
  };
  const KeyframeTiming t = ComputeKeyframeTiming(audit);
  ASSERT_EQ(t.manual.count("ana"), 1u);
  EXPECT_EQ(t.manual.at("ana").count, 2);
  EXPECT_NEAR(t.manual.at("ana").median_s, 450, 1e-6);
  EXPECT_NEAR(t.manual.at("ana").p90_s, 570, 1e-6);
  EXPECT_EQ(t.manual.count("ben"), 0u);
  EXPECT_EQ(t.proposed.at("ana").count, 2);
  EXPECT_NEAR(t.proposed.at("ana").median_s, 3, 1e-6);
  const nlohmann::json j = KeyframeTimingJson(t);
  EXPECT_EQ(j["proposed"]["ana"]["count"], 2);
}

TEST(KeyframeTiming, EventsWrittenThroughTheStoreAreTimed) {
  testing_util::TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok()) << store.status().message();
  SequenceRecord s;
  s.name = "s";
  s.video_path = "s.mp4";
  s.frame_count = 50;
  s.width = 64;
  s.height = 48;
  auto seq = (*store)->AddSequence(s);
  ASSERT_TRUE(seq.ok());
  (*store)->set_author("ana");
  ASSERT_TRUE((*store)->RecordEvent(kOpenFrameAction, FrameTarget(*seq, 7)).ok());
  KeyframeRecord k;
  k.sequence_id = *seq;
  k.frame = 7;
  k.cam_from_twin = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 100));
  ASSERT_TRUE((*store)->PutKeyframe(k).ok());
  const KeyframeTiming t = ComputeKeyframeTiming(*(*store)->ReadAudit());
  ASSERT_EQ(t.manual.count("ana"), 1u);
  EXPECT_EQ(t.manual.at("ana").count, 1);
  EXPECT_GE(t.manual.at("ana").median_s, 0.0);
  EXPECT_LT(t.manual.at("ana").median_s, 10.0);
}

}  // namespace
}  // namespace twinlabel
