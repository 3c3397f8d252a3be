// The generic pose preview (session/pose_preview.h) without a window: accepting it stores a keyframe with the preview's
// provenance as one undo step (a draft of the frame goes and comes back with undo), "use as start" sets the
// working pose as one undo step, and a preview of another frame or sequence is refused and kept.
#include "session/pose_preview.h"
#include "session/registration_preview.h"

#include <gtest/gtest.h>

#include "tests/labelling/export_fixture.h"
#include "tests/session/session_fixtures.h"

namespace twinlabel {
namespace {

using testing::OpenSynth;

Rigid3 Moved(const Rigid3& pose, double dx_mm, double angle_rad) {
  Rigid3 out = pose;
  out.translation.x() += dx_mm;
  out.rotation = (Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitY()) * pose.rotation).normalized();
  return out;
}

TEST(PosePreview, AcceptStoresAKeyframeWithItsProvenanceAsOneUndoStep) {
  testing::SynthProject p = testing::MakeSynthProject("ui_preview_accept", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(3);  // between the GT keyframes 0 and 6, a stored (fused) pose
  ASSERT_EQ(s.keyframes().count(3), 0u);
  const Rigid3 stored = s.pose();
  // A draft at the frame first: accepting the preview must replace it, and undo bring it back.
  const Rigid3 draft = Moved(stored, 2.0, 0.0);
  ASSERT_TRUE(s.SetPose(draft, "align").ok());
  ASSERT_EQ(s.pose_origin(), PoseOrigin::kDraft);
  const size_t steps_before = s.history().NumUndoSteps();

  PosePreview preview;
  const Rigid3 proposed = Moved(stored, -4.0, 0.05);
  ShowPosePreview(preview, s, proposed, "learned", PoseSource::kRegisteredLearned, "3.1 ms");
  EXPECT_TRUE(PosePreviewApplies(preview, s));
  const uint64_t serial = preview.serial;
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  EXPECT_FALSE(preview.active);
  EXPECT_GT(preview.serial, serial);
  ASSERT_EQ(s.keyframes().count(3), 1u);
  EXPECT_EQ(s.keyframes().at(3).source, PoseSource::kRegisteredLearned);
  EXPECT_TRUE(s.keyframes().at(3).cam_from_twin.IsApprox(proposed, 1e-9, 1e-9));
  EXPECT_EQ(s.pose_origin(), PoseOrigin::kKeyframe);
  EXPECT_TRUE(s.pose().IsApprox(proposed, 1e-9, 1e-9));
  EXPECT_EQ(s.history().NumUndoSteps(), steps_before + 1);
  // Stored in the project, not only in the session.
  auto k = s.store().GetKeyframe(s.sequence().id, 3);
  ASSERT_TRUE(k.ok() && *k);
  EXPECT_EQ((*k)->source, PoseSource::kRegisteredLearned);

  ASSERT_TRUE(s.Undo().ok());
  EXPECT_EQ(s.keyframes().count(3), 0u);
  EXPECT_EQ(s.pose_origin(), PoseOrigin::kDraft);
  EXPECT_TRUE(s.pose().IsApprox(draft, 1e-9, 1e-9));
  ASSERT_TRUE(s.Redo().ok());
  EXPECT_EQ(s.keyframes().at(3).source, PoseSource::kRegisteredLearned);
  EXPECT_TRUE(s.pose().IsApprox(proposed, 1e-9, 1e-9));
}

TEST(PosePreview, AcceptOnAKeyframeReplacesItsPoseAndProvenance) {
  testing::SynthProject p = testing::MakeSynthProject("ui_preview_replace", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(6);
  ASSERT_EQ(s.keyframes().count(6), 1u);
  const KeyframeRecord before = s.keyframes().at(6);
  PosePreview preview;
  const Rigid3 proposed = Moved(before.cam_from_twin, 1.5, -0.02);
  ShowPosePreview(preview, s, proposed, "icp", PoseSource::kRegisteredIcp);
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  EXPECT_EQ(s.keyframes().at(6).source, PoseSource::kRegisteredIcp);
  EXPECT_TRUE(s.keyframes().at(6).cam_from_twin.IsApprox(proposed, 1e-9, 1e-9));
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_EQ(s.keyframes().at(6).source, before.source);
  EXPECT_TRUE(s.keyframes().at(6).cam_from_twin.IsApprox(before.cam_from_twin, 1e-9, 1e-9));
}

TEST(PosePreview, UseAsStartSetsTheWorkingPoseUndoably) {
  testing::SynthProject p = testing::MakeSynthProject("ui_preview_start", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(4);
  const Rigid3 stored = s.pose();
  PosePreview preview;
  const Rigid3 proposed = Moved(stored, 3.0, 0.1);
  ShowPosePreview(preview, s, proposed, "learned", PoseSource::kRegisteredLearned);
  ASSERT_TRUE(UsePosePreviewAsStart(preview, s).ok());
  EXPECT_FALSE(preview.active);
  EXPECT_TRUE(s.pose().IsApprox(proposed, 1e-9, 1e-9));
  EXPECT_EQ(s.pose_origin(), PoseOrigin::kDraft);
  EXPECT_EQ(s.keyframes().count(4), 0u);  // only a keyframe on request
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_TRUE(s.pose().IsApprox(stored, 1e-9, 1e-9));
}

TEST(PosePreview, APreviewOfAnotherFrameIsRefusedAndKept) {
  testing::SynthProject p = testing::MakeSynthProject("ui_preview_other", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(2);
  PosePreview preview;
  ShowPosePreview(preview, s, Moved(s.pose(), 1, 0), "learned", PoseSource::kRegisteredLearned);
  s.SetFrame(5);
  EXPECT_FALSE(PosePreviewApplies(preview, s));
  const size_t steps = s.history().NumUndoSteps();
  Status accepted = AcceptPosePreviewAsKeyframe(preview, s);
  EXPECT_FALSE(accepted.ok());
  EXPECT_NE(accepted.message().find("frame 2"), std::string::npos) << accepted.message();
  EXPECT_FALSE(UsePosePreviewAsStart(preview, s).ok());
  EXPECT_TRUE(preview.active);
  EXPECT_EQ(s.history().NumUndoSteps(), steps);
  EXPECT_EQ(s.keyframes().count(5), 0u);
  // Another sequence with the same frame number does not match either.
  ShowPosePreviewAt(preview, s.sequence().id + 1, 5, s.pose(), "icp", PoseSource::kRegisteredIcp);
  EXPECT_FALSE(PosePreviewApplies(preview, s));
  ClearPosePreview(preview);
  EXPECT_FALSE(preview.active);
}

// A doubtful proposal (a snap that did not converge, or matched under half of its points) is refused until the
// user confirms it; then it stores like any other.
TEST(PosePreview, ADoubtfulProposalNeedsAConfirmingClick) {
  testing::SynthProject p = testing::MakeSynthProject("ui_preview_doubt", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(3);
  const Rigid3 proposed = Moved(s.pose(), 3.0, 0.02);
  const std::string doubt = RegistrationDoubt(false, 40, 179);
  EXPECT_NE(doubt.find("did not converge"), std::string::npos) << doubt;
  EXPECT_NE(doubt.find("40 of 179"), std::string::npos) << doubt;
  PosePreview preview;
  ShowPosePreview(preview, s, proposed, "contour snap", PoseSource::kManual, "edge RMS", doubt);
  const size_t steps = s.history().NumUndoSteps();
  const Status refused = AcceptPosePreviewAsKeyframe(preview, s);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("doubtful"), std::string::npos) << refused.message();
  EXPECT_TRUE(preview.active);
  EXPECT_EQ(s.keyframes().count(3), 0u);
  EXPECT_EQ(s.history().NumUndoSteps(), steps);
  ConfirmPosePreviewDoubt(preview);
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  ASSERT_EQ(s.keyframes().count(3), 1u);
  EXPECT_TRUE(s.keyframes().at(3).cam_from_twin.IsApprox(proposed, 1e-9, 1e-9));
  // A new proposal starts unconfirmed.
  ShowPosePreview(preview, s, proposed, "contour snap", PoseSource::kManual, "", doubt);
  EXPECT_FALSE(preview.doubt_confirmed);
}

TEST(RegistrationDoubt, ConvergedAndMostlyMatchedIsNotDoubtful) {
  EXPECT_EQ(RegistrationDoubt(true, 150, 179), "");
  EXPECT_EQ(RegistrationDoubt(true, 90, 179), "");  // just over half
  EXPECT_NE(RegistrationDoubt(true, 89, 179), "");  // just under
  EXPECT_EQ(RegistrationDoubt(false, 179, 179), "did not converge");
  EXPECT_NE(RegistrationDoubt(true, 0.3, 1.0).find("30 %"), std::string::npos);  // ICP fitness
  EXPECT_EQ(RegistrationDoubt(true, 0, 0), "");  // nothing counted
}

}  // namespace
}  // namespace twinlabel
