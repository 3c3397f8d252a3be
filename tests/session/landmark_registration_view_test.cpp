// The Landmarks tab's work without a window (session/landmark_registration_view.h) on synthetic projects: 2D-3D pairs made
// by projecting twin points with a known pose give that pose back with zero residuals and go through the pose
// preview as a keyframe; on a perturbed pose, TRE, target reprojection and mesh-vertex error against the frame's
// label match an independent computation; 3D-3D pairs picked on a synthetic stereo project's cloud land within a
// few mm of the truth; picking refuses without a cloud, with another frame's cloud and away from the cloud.
#include "session/landmark_registration_view.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "labelling/sequence_stereo.h"
#include "session/manipulation.h"
#include "session/registration_preview.h"
#include "session/residual_colors.h"
#include "session/view_crop.h"
#include "tests/labelling/export_fixture.h"
#include "tests/session/session_fixtures.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

using testing::OpenSynth;

const TriangleMesh& Parenchyma(const PatientTwin& twin) {
  return twin.structures.at(static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))).mesh;
}

// n parenchyma vertices spread over the mesh (every k-th), mm in the twin frame.
std::vector<Eigen::Vector3d> SpreadVertices(const PatientTwin& twin, size_t n) {
  const TriangleMesh& m = Parenchyma(twin);
  std::vector<Eigen::Vector3d> out;
  const size_t step = std::max<size_t>(1, m.positions.size() / n);
  for (size_t i = 0; out.size() < n && i < m.positions.size(); i += step) out.push_back(m.positions[i].cast<double>());
  return out;
}

Eigen::Vector2d Project(const Eigen::Matrix3d& K, const Rigid3& cam_from_twin, const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = cam_from_twin * p;
  return {K(0, 0) * c.x() / c.z() + K(0, 2), K(1, 1) * c.y() / c.z() + K(1, 2)};
}

// Adds 2D-3D pairs of twin points and their pixels under a pose.
void AddPixelPairs(LandmarkState& lm, const Session& s, const std::vector<Eigen::Vector3d>& points,
                   const Rigid3& cam_from_twin) {
  for (const Eigen::Vector3d& p : points) {
    ASSERT_TRUE(BeginLandmarkPair(lm, s, p).ok());
    const Status done = CompleteLandmarkPair(lm, s, Project(s.camera().K(), cam_from_twin, p), nullptr);
    ASSERT_TRUE(done.ok()) << done.message();
  }
}

TEST(LandmarkRegistrationView, PixelPairsOfAKnownPoseGiveItBackAndBecomeAKeyframeThroughThePreview) {
  testing::SynthProject p = testing::MakeSynthProject("ui_lmk_pixel", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(3);  // a stored (fused) GT pose, no keyframe
  const Rigid3 truth = p.gt.frames.at(3).cam_from_twin;
  const std::vector<Eigen::Vector3d> points = SpreadVertices(*s.twin(), 10);
  ASSERT_EQ(points.size(), 10u);

  LandmarkState lm;
  AddPixelPairs(lm, s, {points.begin(), points.begin() + 3}, truth);
  EXPECT_FALSE(lm.solution);  // PnP needs 4
  EXPECT_NE(lm.message.find("1 more"), std::string::npos) << lm.message;
  AddPixelPairs(lm, s, {points.begin() + 3, points.end()}, truth);
  ASSERT_TRUE(lm.solution) << lm.solve_error;
  const LandmarkSolution& sol = *lm.solution;
  EXPECT_EQ(sol.pairs, 10);
  EXPECT_EQ(sol.frame, 3);
  EXPECT_TRUE(sol.cam_from_twin.IsApprox(truth, 1e-6, 1e-4))
      << TranslationDistance(sol.cam_from_twin, truth) << " mm, " << RotationDistance(sol.cam_from_twin, truth);
  ASSERT_EQ(sol.residuals.size(), 10u);
  for (double r : sol.residuals) EXPECT_LT(r, 1e-6);
  EXPECT_LT(sol.rms, 1e-6);
  // The label of frame 3 is its stored GT pose: every error against it is ~0.
  ASSERT_TRUE(sol.label);
  EXPECT_EQ(sol.label_source, "fused");
  EXPECT_EQ(sol.targets.size(), LandmarkTargets(*s.twin()).size());
  EXPECT_GE(sol.targets.size(), 2u);  // parenchyma and tumour at least
  EXPECT_LT(sol.tre_max_mm, 1e-4);
  EXPECT_LT(sol.mesh_vertex_error_mm, 1e-4);

  // Through the preview, as the panel does: accepted as the frame's keyframe with the landmark provenance.
  PosePreview preview;
  RefreshLandmarkPreview(preview, lm);
  ASSERT_TRUE(PosePreviewApplies(preview, s));
  EXPECT_EQ(preview.owner, kLandmarkOwner);
  EXPECT_NE(preview.figures.find("2D-3D"), std::string::npos) << preview.figures;
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  ASSERT_EQ(s.keyframes().count(3), 1u);
  EXPECT_EQ(s.keyframes().at(3).source, kLandmarkProvenance);
  EXPECT_TRUE(s.keyframes().at(3).cam_from_twin.IsApprox(truth, 1e-6, 1e-4));
  // The accepted keyframe is now the frame's label; the figures follow it, and follow the undo back.
  EXPECT_TRUE(RefreshLandmarkLabel(lm, s));
  EXPECT_EQ(lm.solution->label_source, PoseSourceName(kLandmarkProvenance));
  EXPECT_FALSE(RefreshLandmarkLabel(lm, s));
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_EQ(s.keyframes().count(3), 0u);
  EXPECT_TRUE(RefreshLandmarkLabel(lm, s));
  EXPECT_EQ(lm.solution->label_source, "fused");
  // A click outside the image is refused.
  ASSERT_TRUE(BeginLandmarkPair(lm, s, points[0]).ok());
  EXPECT_FALSE(CompleteLandmarkPair(lm, s, Eigen::Vector2d(-20, 40), nullptr).ok());
  lm.pairs.pop_back();

  // A misplaced click is the pair with the largest residual, coloured towards red.
  lm.pairs[2].pixel += Eigen::Vector2d(16, -12);
  ResolveLandmarks(lm, s);
  ASSERT_TRUE(lm.solution) << lm.solve_error;
  const std::vector<double>& r = lm.solution->residuals;
  EXPECT_EQ(std::max_element(r.begin(), r.end()) - r.begin(), 2);
  std::printf("[ landmarks pixel ] misplaced click 20 px: residual %.2f px, RMS %.2f px\n", r[2], lm.solution->rms);
  EXPECT_GT(r[2], 4.0);
  const Eigen::Vector3f worst = ResidualColor(r[2], LandmarkResidualScale(LandmarkMode::kPixel));
  EXPECT_GT(worst.x(), worst.y());

  // Dropping the worst pair removes the misplaced one and gives the truth back.
  ASSERT_TRUE(RemoveWorstLandmarkPair(lm, s));
  ASSERT_EQ(lm.pairs.size(), 9u);
  ASSERT_TRUE(lm.solution);
  EXPECT_TRUE(lm.solution->cam_from_twin.IsApprox(truth, 1e-6, 1e-4));

  // Removing pairs below 4 withdraws the solution and the landmark preview, not another owner's.
  while (lm.pairs.size() > 3) RemoveLandmarkPair(lm, s, 0);
  EXPECT_FALSE(lm.solution);
  RefreshLandmarkPreview(preview, lm);
  EXPECT_FALSE(preview.active);
  ShowPosePreview(preview, s, truth, "icp", PoseSource::kRegisteredIcp);
  RefreshLandmarkPreview(preview, lm);
  EXPECT_TRUE(preview.active);
  EXPECT_EQ(preview.owner, "icp");
}

TEST(LandmarkRegistrationView, ErrorsOfAPerturbedPoseAgainstTheLabelMatchAnIndependentComputation) {
  testing::SynthProject p = testing::MakeSynthProject("ui_lmk_metrics", 12, 160, 128, 6);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(6);  // a GT keyframe
  const Rigid3 truth = p.gt.frames.at(6).cam_from_twin;
  const Rigid3 off = truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(4 * M_PI / 180, Eigen::Vector3d(1, 0, 1)
                                                                                            .normalized())),
                                    Eigen::Vector3d(2.0, -1.5, 3.0));
  LandmarkState lm;
  AddPixelPairs(lm, s, SpreadVertices(*s.twin(), 8), off);
  ASSERT_TRUE(lm.solution) << lm.solve_error;
  const LandmarkSolution& sol = *lm.solution;
  EXPECT_TRUE(sol.cam_from_twin.IsApprox(off, 1e-6, 1e-4));
  ASSERT_TRUE(sol.label);
  EXPECT_EQ(sol.label_source, PoseSourceName(s.keyframes().at(6).source));
  EXPECT_TRUE(sol.label->IsApprox(truth, 1e-9, 1e-9));

  const Eigen::Matrix3d K = s.camera().K();
  double tre_sum = 0, tre_max = 0;
  const std::vector<LandmarkTargetError> targets = LandmarkTargets(*s.twin());
  ASSERT_EQ(sol.targets.size(), targets.size());
  for (size_t i = 0; i < targets.size(); ++i) {
    const Eigen::Vector3d c = targets[i].point_in_twin;
    const double tre = (off * c - truth * c).norm();
    EXPECT_EQ(sol.targets[i].name, targets[i].name);
    EXPECT_NEAR(sol.targets[i].tre_mm, tre, 1e-4);
    EXPECT_NEAR(sol.targets[i].reprojection_px, (Project(K, off, c) - Project(K, truth, c)).norm(), 1e-3);
    tre_sum += tre;
    tre_max = std::max(tre_max, tre);
  }
  EXPECT_NEAR(sol.tre_mean_mm, tre_sum / static_cast<double>(targets.size()), 1e-4);
  EXPECT_NEAR(sol.tre_max_mm, tre_max, 1e-4);
  EXPECT_GT(sol.tre_mean_mm, 2.0);  // the perturbation is visible, so a metric stuck at 0 fails
  const TriangleMesh& m = Parenchyma(*s.twin());
  double vertex_sum = 0;
  for (const auto& v : m.positions) vertex_sum += (off * v.cast<double>() - truth * v.cast<double>()).norm();
  EXPECT_NEAR(sol.mesh_vertex_error_mm, vertex_sum / static_cast<double>(m.positions.size()), 1e-4);
  EXPECT_GT(sol.mesh_vertex_error_mm, 2.0);
  std::printf("[ landmarks metrics ] TRE %.2f mm (max %.2f), targets %.1f px, vertices %.2f mm; %s\n",
              sol.tre_mean_mm, sol.tre_max_mm, sol.target_reprojection_mean_px, sol.mesh_vertex_error_mm,
              sol.figures.c_str());

  // Pairs belong to their frame: another frame's clicks are refused.
  s.SetFrame(7);
  EXPECT_FALSE(BeginLandmarkPair(lm, s, Eigen::Vector3d(1, 2, 3)).ok());
}

TEST(LandmarkRegistrationView, FrameWithoutLabelHasNoTreAndMonoSequenceRefuses3d) {
  testing::SynthProject p = testing::MakeSynthProject("ui_lmk_nolabel", 12, 160, 128, 6, /*keyframes_only=*/true);
  auto session = OpenSynth(p);
  ASSERT_NE(session, nullptr);
  Session& s = *session;
  s.SetFrame(3);
  LandmarkState lm;
  RefreshLandmarkStereo(lm, s);
  EXPECT_FALSE(lm.has_stereo);
  const Status refused = SetLandmarkMode(lm, LandmarkMode::kPoint);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("no right view"), std::string::npos) << refused.message();
  EXPECT_EQ(lm.mode, LandmarkMode::kPixel);
  AddPixelPairs(lm, s, SpreadVertices(*s.twin(), 5), p.gt.frames.at(3).cam_from_twin);
  ASSERT_TRUE(lm.solution) << lm.solve_error;
  EXPECT_FALSE(lm.solution->label);
  EXPECT_TRUE(lm.solution->targets.empty());
}

TEST(LandmarkRegistrationView, PickCloudPointTakesTheNearestProjectionAndRefusesWithReasons) {
  const Eigen::Matrix3d K = (Eigen::Matrix3d() << 500, 0, 320, 0, 500, 256, 0, 0, 1).finished();
  EXPECT_NE(PickCloudPoint(nullptr, 1, 3, K, {320, 256}).status().message().find("Register tab"), std::string::npos);
  FrameCloud cloud;
  cloud.sequence_id = 1;
  cloud.frame = 3;
  cloud.points = {{0, 0, 200}, {2, 0, 200}, {0, 0, 100}, {10, 10, 150}};  // #0 and #2 both project to (320, 256)
  auto pick = PickCloudPoint(&cloud, 1, 3, K, {320.5, 256.0});
  ASSERT_TRUE(pick.ok()) << pick.status().message();
  EXPECT_EQ(pick->index, 2u);  // the tie goes to the point nearer the camera
  EXPECT_NEAR(pick->distance_px, 0.5, 1e-9);
  pick = PickCloudPoint(&cloud, 1, 3, K, {324.0, 256.5});
  ASSERT_TRUE(pick.ok());
  EXPECT_EQ(pick->index, 1u);  // (325, 256)
  EXPECT_TRUE(pick->pixel.isApprox(Eigen::Vector2d(325, 256)));
  EXPECT_NE(PickCloudPoint(&cloud, 1, 3, K, {100, 100}).status().message().find("no stereo cloud point within"),
            std::string::npos);
  EXPECT_NE(PickCloudPoint(&cloud, 1, 4, K, {320, 256}).status().message().find("frame 3"), std::string::npos);
  EXPECT_FALSE(PickCloudPoint(&cloud, 2, 3, K, {320, 256}).ok());
}

TEST(LandmarkRegistrationView, ResidualColoursRunFromGreenToRed) {
  const Eigen::Vector3f zero = ResidualColor(0, 8), high = ResidualColor(20, 8);
  const Eigen::Vector3f mid = ResidualColor(4, 8), nan = ResidualColor(std::nan(""), 8);
  EXPECT_GT(zero.y(), 0.7f);
  EXPECT_LT(zero.x(), 0.1f);
  EXPECT_GT(high.x(), 0.9f);
  EXPECT_LT(high.y(), 0.1f);
  EXPECT_GT(mid.x(), 0.9f);
  EXPECT_GT(mid.y(), 0.7f);
  EXPECT_FLOAT_EQ(nan.x(), nan.y());
}

TEST(LandmarkRegistrationView, PointPairsPickedOnTheStereoCloudLandWithinAFewMm) {
  testing::StereoProject p = testing::MakeStereoProject("ui_lmk_stereo", {.frames = 8});
  auto opened = Session::Open(p.path);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  Session& s = **opened;
  s.SetFrame(6);  // a GT keyframe: the working pose and the label are the truth
  const Rigid3 truth = p.gt.frames.at(6).cam_from_twin;
  ASSERT_TRUE(s.pose().IsApprox(truth, 1e-9, 1e-6));

  LandmarkState lm;
  RefreshLandmarkStereo(lm, s);
  ASSERT_TRUE(lm.has_stereo) << lm.stereo_why;
  ASSERT_TRUE(SetLandmarkMode(lm, LandmarkMode::kPoint).ok());

  // Without a cloud the image click is refused and the pair waits for its image side.
  const CameraModel pinhole = s.camera().WithoutDistortion();
  auto box = ProjectedTwinBox(*s.twin(), truth, pinhole);
  ASSERT_TRUE(box);
  const Eigen::Vector2d centre((box->x0 + box->x1) / 2, (box->y0 + box->y1) / 2);
  auto centre_hit = PickTwin(*s.twin(), truth, pinhole, centre);
  ASSERT_TRUE(centre_hit);
  ASSERT_TRUE(BeginLandmarkPair(lm, s, centre_hit->point_in_twin).ok());
  const Status no_cloud = CompleteLandmarkPair(lm, s, centre, nullptr);
  EXPECT_FALSE(no_cloud.ok());
  EXPECT_NE(no_cloud.message().find("reconstruct the stereo cloud in the Register tab"), std::string::npos)
      << no_cloud.message();
  EXPECT_FALSE(lm.pairs.back().has_pixel);

  auto stereo = LoadSequenceStereo(s.store(), s.sequence());
  ASSERT_TRUE(stereo.ok() && stereo->has_value());
  RegistrationOutcome cloud = RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kStereoCloud, *stereo, {}));
  ASSERT_TRUE(cloud.status.ok()) << cloud.status.message();
  ASSERT_TRUE(cloud.cloud);

  // Pairs as the expert makes them: a twin surface point under a pixel of the twin's region, then that pixel on
  // the cloud (a grid over the inner part of the projected box).
  ClearLandmarkPairs(lm);
  int refused = 0;
  for (double fy : {0.25, 0.42, 0.58, 0.75})
    for (double fx : {0.25, 0.42, 0.58, 0.75}) {
      const Eigen::Vector2d px(box->x0 + fx * (box->x1 - box->x0), box->y0 + fy * (box->y1 - box->y0));
      auto hit = PickTwin(*s.twin(), truth, pinhole, px);
      if (!hit) continue;
      ASSERT_TRUE(BeginLandmarkPair(lm, s, hit->point_in_twin).ok());
      if (!CompleteLandmarkPair(lm, s, px, cloud.cloud.get()).ok()) ++refused;
    }
  ASSERT_TRUE(lm.solution) << lm.solve_error << " (" << CompleteLandmarkPairs(lm) << " pairs, " << refused
                           << " refused)";
  // SGBM gets whole patches of this low-texture scene wrong by tens of mm; the residual colour map shows them red
  // and the expert drops the worst pair while the FRE is high (only what the panel shows is used here, not the
  // truth).
  const double fre_all = lm.solution->rms;
  const Rigid3 pose_all = lm.solution->cam_from_twin;
  int dropped = 0;
  while (lm.solution && lm.solution->rms > 2.5 && lm.solution->pairs > 6 && RemoveWorstLandmarkPair(lm, s)) ++dropped;
  ASSERT_TRUE(lm.solution) << lm.solve_error;
  std::printf("[ landmarks 3D-3D stereo ] all pairs: FRE %.2f mm, translation %.2f mm, rotation %.2f deg; "
              "%d worst dropped\n",
              fre_all, TranslationDistance(pose_all, truth), RotationDistance(pose_all, truth) * 180 / M_PI, dropped);
  const LandmarkSolution& sol = *lm.solution;
  const double t_err = TranslationDistance(sol.cam_from_twin, truth);
  const double r_err = RotationDistance(sol.cam_from_twin, truth) * 180 / M_PI;
  std::printf("[ landmarks 3D-3D stereo ] %d pairs (%d refused) on %zu cloud points: FRE %.2f mm (max %.2f), "
              "translation %.2f mm, rotation %.2f deg, TRE %.2f mm, vertices %.2f mm\n",
              sol.pairs, refused, cloud.cloud->points.size(), sol.rms, sol.max_residual, t_err, r_err,
              sol.tre_mean_mm, sol.mesh_vertex_error_mm);
  EXPECT_GE(sol.pairs, 6);
  EXPECT_EQ(sol.mode, LandmarkMode::kPoint);
  EXPECT_LT(t_err, 4.0);
  EXPECT_LT(r_err, 4.0);
  EXPECT_LT(sol.rms, 3.0);
  ASSERT_TRUE(sol.label);
  EXPECT_LT(sol.mesh_vertex_error_mm, 4.0);
  EXPECT_NE(sol.figures.find("FRE"), std::string::npos);

  // The cloud of frame 6 is refused at frame 5.
  s.SetFrame(5);
  EXPECT_NE(PickCloudPoint(cloud.cloud.get(), s.sequence().id, s.frame(), s.camera().K(), centre)
                .status()
                .message()
                .find("frame 6"),
            std::string::npos);
}

}  // namespace
}  // namespace twinlabel
