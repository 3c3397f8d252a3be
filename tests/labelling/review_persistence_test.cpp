// Issue 19: an expert's review of an anomaly flag survives re-checks while the poses under it are unchanged, and
// the flag is re-opened (with the reason in its note and in the audit log) when they change.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "labelling/anomaly_check.h"
#include "labelling/review_commands.h"
#include "labelling/review_digest.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/export_fixture.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;

std::vector<FramePose> SomePoses(std::mt19937& rng, int n) {
  std::vector<FramePose> poses;
  for (int i = 0; i < n; ++i) poses.push_back({i, RandomPose(rng), PoseSource::kFused, {}});
  return poses;
}

TEST(ReviewDigest, IgnoresRowOrderAndRoundingNoiseButNotChanges) {
  std::mt19937 rng(5);
  std::vector<FramePose> poses = SomePoses(rng, 20);
  std::vector<KeyframeRecord> keys(1);
  keys[0].frame = 10;
  keys[0].cam_from_twin = poses[10].cam_from_twin;
  const std::string digest = PoseDigest(keys, poses, 5, 14);
  EXPECT_EQ(digest.rfind("pd1:", 0), 0u) << digest;
  EXPECT_EQ(digest.size(), 36u);

  std::vector<FramePose> shuffled = poses;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  EXPECT_EQ(PoseDigest(keys, shuffled, 5, 14), digest);

  // Floating-point noise far below 1e-6 mm / 1e-9 rad is no change.
  std::vector<FramePose> noisy = poses;
  for (FramePose& p : noisy) {
    p.cam_from_twin.translation += Eigen::Vector3d::Constant(3e-12);
    const Eigen::Quaterniond tiny(Eigen::AngleAxisd(2e-14, Eigen::Vector3d::UnitX()));
    p.cam_from_twin.rotation = (p.cam_from_twin.rotation * tiny).normalized();
  }
  EXPECT_EQ(PoseDigest(keys, noisy, 5, 14), digest);
  // The same rotation as the negated quaternion is the same pose.
  std::vector<FramePose> negated = poses;
  for (FramePose& p : negated) p.cam_from_twin.rotation.coeffs() *= -1.0;
  EXPECT_EQ(PoseDigest(keys, negated, 5, 14), digest);

  // Outside the range nothing counts; inside, a 1 micrometre move, a small turn, a source, a keyframe all do.
  std::vector<FramePose> changed = poses;
  changed[15].cam_from_twin.translation.x() += 5.0;
  changed[4].cam_from_twin.translation.x() += 5.0;
  EXPECT_EQ(PoseDigest(keys, changed, 5, 14), digest);
  changed = poses;
  changed[7].cam_from_twin.translation.y() += 1e-3;
  EXPECT_NE(PoseDigest(keys, changed, 5, 14), digest);
  changed = poses;
  changed[7].cam_from_twin.rotation =
      (changed[7].cam_from_twin.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(1e-6, Eigen::Vector3d::UnitZ())))
          .normalized();
  EXPECT_NE(PoseDigest(keys, changed, 5, 14), digest);
  changed = poses;
  changed[7].source = PoseSource::kInterpolated;
  EXPECT_NE(PoseDigest(keys, changed, 5, 14), digest);
  std::vector<KeyframeRecord> moved = keys;
  moved[0].cam_from_twin.translation.z() += 0.01;
  EXPECT_NE(PoseDigest(moved, poses, 5, 14), digest);
  EXPECT_NE(PoseDigest({}, poses, 5, 14), digest);
  changed = poses;
  changed.erase(changed.begin() + 8);
  EXPECT_NE(PoseDigest(keys, changed, 5, 14), digest);
}

// The synthetic project of the export tests with two wrong poses: frame 20 teleported by 40 mm (abrupt
// translation flags) and frame 29 behind the camera.
class ReviewPersistence : public ::testing::Test {
 protected:
  void SetUp() override {
    p_ = testing::MakeSynthProject("review_persist", 36);
    p_.store->set_author("ann");
    FramePose teleport{20, p_.gt.frames[20].cam_from_twin, PoseSource::kFused, {}};
    teleport.cam_from_twin.translation.x() += 40;
    FramePose behind{29, p_.gt.frames[29].cam_from_twin, PoseSource::kFused, {}};
    behind.cam_from_twin.translation.z() = -100;
    ASSERT_TRUE(p_.store->WriteFramePoses(p_.sequence.id, {teleport, behind}).ok());
    auto first = RunAnomalyCheck(*p_.store, p_.sequence);
    ASSERT_TRUE(first.ok()) << first.status().message();
    ASSERT_GE(first->open.size(), 2u);
    flags_ = first->open;
  }
  void TearDown() override { std::filesystem::remove_all(p_.dir); }

  std::vector<AnomalyRecord> Stored() {
    auto list = p_.store->ListAnomalies(p_.sequence.id);
    EXPECT_TRUE(list.ok());
    return list.ok() ? *list : std::vector<AnomalyRecord>{};
  }
  int64_t CountOpen() {
    int64_t n = 0;
    for (const AnomalyRecord& a : Stored()) n += a.review == ReviewState::kOpen;
    return n;
  }
  void ReviewAll(UndoStack& history, ReviewState state, const std::string& note) {
    std::vector<std::unique_ptr<EditCommand>> commands;
    for (const AnomalyRecord& a : Stored())
      if (a.review == ReviewState::kOpen) commands.push_back(MakeReviewAnomaly(p_.sequence.id, a.id, state, note));
    ASSERT_TRUE(history.ApplyGroup("review all", std::move(commands)).ok());
  }

  testing::SynthProject p_;
  std::vector<AnomalyRecord> flags_;
};

TEST_F(ReviewPersistence, ReviewedFlagsStayReviewedWithoutDuplicatesOverUnchangedPoses) {
  UndoStack history(*p_.store);
  ReviewAll(history, ReviewState::kAccepted, "instrument bump");
  for (const AnomalyRecord& a : Stored()) {
    EXPECT_EQ(a.review, ReviewState::kAccepted);
    EXPECT_EQ(a.reviewed_digest.rfind("pd1:", 0), 0u) << a.reviewed_digest;
  }
  for (int round = 0; round < 2; ++round) {
    auto again = RunAnomalyCheck(*p_.store, p_.sequence);
    ASSERT_TRUE(again.ok()) << again.status().message();
    EXPECT_TRUE(again->open.empty()) << again->open.front().type << " at " << again->open.front().first;
    EXPECT_TRUE(again->reopened.empty());
    EXPECT_EQ(again->reviewed_kept, static_cast<int64_t>(flags_.size()));
    EXPECT_EQ(again->reviewed_not_detected, 0);
    EXPECT_EQ(Stored().size(), flags_.size());
    EXPECT_EQ(CountOpen(), 0);
  }
  // Re-writing the very same poses (as re-tracking an unchanged interval does) keeps every review.
  auto poses = p_.store->ReadFramePoses(p_.sequence.id);
  ASSERT_TRUE(poses.ok());
  ASSERT_TRUE(p_.store->DeleteFramePoses(p_.sequence.id, 0, 35).ok());
  ASSERT_TRUE(p_.store->WriteFramePoses(p_.sequence.id, *poses, "track").ok());
  auto rewritten = RunAnomalyCheck(*p_.store, p_.sequence);
  ASSERT_TRUE(rewritten.ok());
  EXPECT_TRUE(rewritten->open.empty());
  EXPECT_TRUE(rewritten->reopened.empty());
  EXPECT_EQ(CountOpen(), 0);
}

TEST_F(ReviewPersistence, ChangedPosesReopenExactlyTheirFlagWithTheReasonAndAnAuditRow) {
  UndoStack history(*p_.store);
  ReviewAll(history, ReviewState::kAccepted, "instrument bump");
  // Frame 20 moves a further 5 mm: still a jump, but not the poses the expert accepted.
  auto pose = p_.store->ReadFramePose(p_.sequence.id, 20);
  ASSERT_TRUE(pose.ok() && pose->has_value());
  FramePose moved = **pose;
  moved.cam_from_twin.translation.x() += 5.0;
  ASSERT_TRUE(p_.store->WriteFramePoses(p_.sequence.id, {moved}).ok());
  std::vector<int64_t> under_20;
  for (const AnomalyRecord& a : Stored())
    if (a.first <= 20 && 20 <= a.last) under_20.push_back(a.id);
  ASSERT_FALSE(under_20.empty());
  const int64_t audit_before = static_cast<int64_t>(p_.store->ReadAudit()->size());

  auto check = RunAnomalyCheck(*p_.store, p_.sequence);
  ASSERT_TRUE(check.ok()) << check.status().message();
  std::vector<int64_t> reopened;
  for (const AnomalyRecord& a : check->reopened) reopened.push_back(a.id);
  // Only flags over frame 20 can be re-opened (one of them no longer detected would stay accepted): here all are.
  std::sort(reopened.begin(), reopened.end());
  EXPECT_EQ(reopened, under_20);
  EXPECT_EQ(check->reviewed_kept + check->reviewed_not_detected,
            static_cast<int64_t>(flags_.size() - reopened.size()));
  EXPECT_TRUE(check->open.empty());  // the re-opened flag is the detection: no duplicate
  EXPECT_EQ(CountOpen(), static_cast<int64_t>(reopened.size()));
  EXPECT_EQ(Stored().size(), flags_.size());
  for (const AnomalyRecord& a : Stored()) {
    const bool is_reopened = std::count(reopened.begin(), reopened.end(), a.id) > 0;
    if (!is_reopened) {
      EXPECT_EQ(a.review, ReviewState::kAccepted);
      continue;
    }
    EXPECT_EQ(a.review, ReviewState::kOpen);
    EXPECT_EQ(a.reviewed_digest, "");
    EXPECT_NE(a.note.find("re-opened: poses of frames " + std::to_string(a.first) + ".." + std::to_string(a.last) +
                          " changed since the review (accepted by ann at "),
              std::string::npos)
        << a.note;
    EXPECT_NE(a.note.find("instrument bump"), std::string::npos) << a.note;  // the expert's note is kept
  }
  auto audit = p_.store->ReadAudit(0);
  ASSERT_TRUE(audit.ok());
  std::vector<std::string> reopen_targets;
  for (size_t i = static_cast<size_t>(audit_before); i < audit->size(); ++i)
    if ((*audit)[i].action == "reopen_anomaly") reopen_targets.push_back((*audit)[i].target);
  ASSERT_EQ(reopen_targets.size(), reopened.size());
  for (int64_t id : reopened)
    EXPECT_EQ(std::count(reopen_targets.begin(), reopen_targets.end(), "anomaly " + std::to_string(id)), 1) << id;

  // Reviewed again over the new poses: kept by the next check.
  ReviewAll(history, ReviewState::kAccepted, "checked again");
  auto settled = RunAnomalyCheck(*p_.store, p_.sequence);
  ASSERT_TRUE(settled.ok());
  EXPECT_TRUE(settled->reopened.empty());
  EXPECT_EQ(CountOpen(), 0);
}

TEST_F(ReviewPersistence, FlagsNoLongerDetectedAreKeptAndCounted) {
  UndoStack history(*p_.store);
  ReviewAll(history, ReviewState::kFixed, "");
  // The expert fixes frame 29: its behind-camera flag is not detected any more, but stays as the expert's record.
  FramePose fixed{29, p_.gt.frames[29].cam_from_twin, PoseSource::kFused, {}};
  ASSERT_TRUE(p_.store->WriteFramePoses(p_.sequence.id, {fixed}).ok());
  int64_t near_29 = 0;
  for (const AnomalyRecord& a : Stored()) near_29 += a.last >= 28 && a.first <= 30;
  auto check = RunAnomalyCheck(*p_.store, p_.sequence);
  ASSERT_TRUE(check.ok());
  EXPECT_GE(check->reviewed_not_detected, 1);
  EXPECT_LE(check->reviewed_not_detected, near_29);
  EXPECT_EQ(check->reviewed_kept + check->reviewed_not_detected + static_cast<int64_t>(check->reopened.size()),
            static_cast<int64_t>(flags_.size()));
  EXPECT_EQ(Stored().size(), flags_.size() + check->open.size());
  for (const AnomalyRecord& a : Stored())
    if (a.type == "behind_camera") EXPECT_EQ(a.review, ReviewState::kFixed);
}

TEST_F(ReviewPersistence, UndoRestoresTheReviewDigestAndOldReviewsGetOne) {
  const AnomalyRecord target = Stored().front();
  UndoStack history(*p_.store);
  ASSERT_TRUE(history.Apply(MakeReviewAnomaly(p_.sequence.id, target.id, ReviewState::kAccepted, "ok")).ok());
  const std::string accepted_digest = Stored().front().reviewed_digest;
  ASSERT_FALSE(accepted_digest.empty());
  ASSERT_TRUE(history.Apply(MakeReviewAnomaly(p_.sequence.id, target.id, ReviewState::kOpen, "look again")).ok());
  EXPECT_EQ(Stored().front().reviewed_digest, "");
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_EQ(Stored().front().review, ReviewState::kAccepted);
  EXPECT_EQ(Stored().front().reviewed_digest, accepted_digest);

  // A review from before digests were recorded (schema v3): kept by the check, which records the digest.
  testing_util::RawExec(p_.store->path(), "UPDATE anomalies SET reviewed_digest = ''");
  auto check = RunAnomalyCheck(*p_.store, p_.sequence);
  ASSERT_TRUE(check.ok());
  EXPECT_EQ(check->digests_recorded, 1);
  EXPECT_EQ(check->reviewed_kept, 1);
  EXPECT_EQ(Stored().front().review, ReviewState::kAccepted);
  EXPECT_EQ(Stored().front().reviewed_digest, accepted_digest);
}

}  // namespace
}  // namespace twinlabel
