#include "tracking/landmark_registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tests/tracking/partial_surface.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(size_t n, uint32_t seed, double half_extent = 50) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half_extent, half_extent);
  std::vector<Eigen::Vector3d> pts;
  for (size_t i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

std::vector<Eigen::Vector3d> Map(const Rigid3& pose, const std::vector<Eigen::Vector3d>& pts, double scale = 1.0) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts) out.push_back(scale * (pose.rotation * p) + pose.translation);
  return out;
}

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 800, 0, 319.5, 0, 790, 255.5, 0, 0, 1;
  return K;
}

std::vector<Eigen::Vector2d> Project(const Eigen::Matrix3d& K, const Rigid3& cam_from_model,
                                     const std::vector<Eigen::Vector3d>& pts) {
  std::vector<Eigen::Vector2d> px;
  for (const auto& p : pts) {
    const Eigen::Vector3d c = cam_from_model * p;
    px.emplace_back(K(0, 0) * c.x() / c.z() + K(0, 2), K(1, 1) * c.y() / c.z() + K(1, 2));
  }
  return px;
}

TEST(PointPairRegistration, ExactOnNoiseFreePairs) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid3 truth = testing::RandomPose(rng, 200);
    const auto source = RandomPoints(3 + trial, 10 + trial);  // from the minimal 3 pairs up
    auto r = RegisterPointPairs(source, Map(truth, source));
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(r->target_from_source.IsApprox(truth, 1e-9, 1e-9)) << "trial " << trial;
    EXPECT_DOUBLE_EQ(r->scale, 1.0);
    EXPECT_LT(r->fre_mm, 1e-9);
    ASSERT_EQ(r->residuals_mm.size(), source.size());
    EXPECT_LT(r->max_residual_mm, 1e-9);
  }
}

TEST(PointPairRegistration, RecoversScaleWhenAskedAndIgnoresItOtherwise) {
  std::mt19937 rng(4);
  const Rigid3 truth = testing::RandomPose(rng, 100);
  const auto source = RandomPoints(8, 5);
  const auto target = Map(truth, source, 1.7);
  PointPairRegistrationOptions o;
  o.estimate_scale = true;
  auto r = RegisterPointPairs(source, target, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(r->scale, 1.7, 1e-12);
  EXPECT_TRUE(r->target_from_source.IsApprox(truth, 1e-9, 1e-9));
  EXPECT_LT(r->fre_mm, 1e-9);
  // Rigid fit of scaled pairs: the rotation is still right, but the residuals show the scale mismatch.
  auto rigid = RegisterPointPairs(source, target);
  ASSERT_TRUE(rigid.ok());
  EXPECT_LT(RotationDistance(rigid->target_from_source, truth), 1e-9);
  EXPECT_GT(rigid->fre_mm, 5.0);
}

TEST(PointPairRegistration, PlanarLandmarksAreEnough) {
  std::mt19937 rng(6);
  const Rigid3 truth = testing::RandomPose(rng, 100);
  std::vector<Eigen::Vector3d> source = {{0, 0, 0}, {40, 0, 0}, {0, 30, 0}, {25, 25, 0}};
  auto r = RegisterPointPairs(source, Map(truth, source));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->target_from_source.IsApprox(truth, 1e-9, 1e-9));
}

TEST(PointPairRegistration, SensibleUnderNoise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.5);  // mm per axis, a careful manual pick
  const auto source = RandomPoints(12, 8, 40);
  std::vector<Eigen::Vector3d> targets_in_source = RandomPoints(20, 9, 30);
  double fre_sum = 0, tre_sum = 0;
  const int trials = 50;
  for (int trial = 0; trial < trials; ++trial) {
    const Rigid3 truth = testing::RandomPose(rng, 100);
    auto target = Map(truth, source);
    for (auto& p : target) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    auto r = RegisterPointPairs(source, target);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(RotationDistance(r->target_from_source, truth) * 180 / M_PI, 2.0);
    EXPECT_NEAR(r->fre_mm, FiducialRegistrationError(source, target, r->target_from_source), 1e-9);
    fre_sum += r->fre_mm;
    tre_sum += TargetRegistrationError(targets_in_source, r->target_from_source, truth).rms;
  }
  // Expected FRE^2 = (1 - 2/N) * 3 sigma^2 (Fitzpatrick): about 0.79 mm for N = 12, sigma = 0.5.
  const double fre = fre_sum / trials, tre = tre_sum / trials;
  std::printf("[ figures ] 3D landmarks, 12 pairs, sigma 0.5 mm: mean FRE %.3f mm, mean TRE (inside the pairs' "
              "hull) %.3f mm\n", fre, tre);
  EXPECT_GT(fre, 0.6);
  EXPECT_LT(fre, 1.0);
  EXPECT_LT(tre, 0.6);  // points inside the fiducial configuration are registered better than the fiducials
}

TEST(PointPairRegistration, RejectsTooFewMismatchedNonFiniteAndCollinearPairs) {
  const auto pts = RandomPoints(5, 11);
  auto two = RegisterPointPairs({pts[0], pts[1]}, {pts[0], pts[1]});
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.status().message().find("at least 3"), std::string::npos) << two.status().message();
  EXPECT_FALSE(RegisterPointPairs(pts, {pts[0], pts[1], pts[2]}).ok());
  auto bad = pts;
  bad[2].y() = std::numeric_limits<double>::quiet_NaN();
  auto nan = RegisterPointPairs(bad, pts);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("NaN"), std::string::npos);
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {10, 10, 10}, {20, 20, 20}, {-5, -5, -5}};
  auto collinear = RegisterPointPairs(line, line);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.status().message().find("collinear"), std::string::npos);
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(RegisterPointPairs(same, same).ok());
  // Almost on a line (1e-6 mm off over 30 mm) is still degenerate at the default tolerance.
  auto nearly = line;
  nearly[3] += Eigen::Vector3d(0, 1e-6, 0);
  EXPECT_FALSE(RegisterPointPairs(nearly, nearly).ok());
}

TEST(PixelPointRegistration, ExactOnNoiseFreePairs) {
  const Eigen::Matrix3d K = TestK();
  std::mt19937 rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    // A model about 60 mm across, 150-250 mm in front of the camera, at any orientation.
    Rigid3 truth = testing::RandomPose(rng, 20);
    truth.translation.z() = 150 + 10 * trial;
    const auto points = RandomPoints(4 + trial, 20 + trial, 30);  // from the minimal 4 pairs up
    auto r = RegisterPixelPoints(Project(K, truth, points), points, K);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(r->cam_from_source.IsApprox(truth, 1e-9, 1e-9))
        << "trial " << trial << ": " << RotationDistance(r->cam_from_source, truth) << " rad, "
        << TranslationDistance(r->cam_from_source, truth) << " mm";
    ASSERT_EQ(r->residuals_px.size(), points.size());
    EXPECT_LT(r->max_residual_px, 1e-8);
  }
}

TEST(PixelPointRegistration, CoplanarPointsAndNoise) {
  const Eigen::Matrix3d K = TestK();
  std::mt19937 rng(13);
  const Rigid3 truth(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0.5).normalized())),
                     Eigen::Vector3d(5, -8, 180));
  const std::vector<Eigen::Vector3d> plane = {{-30, -20, 0}, {30, -20, 0}, {30, 25, 0}, {-30, 25, 0}, {0, 0, 0}};
  auto exact = RegisterPixelPoints(Project(K, truth, plane), plane, K);
  ASSERT_TRUE(exact.ok()) << exact.status().message();
  EXPECT_TRUE(exact->cam_from_source.IsApprox(truth, 1e-9, 1e-9));

  std::normal_distribution<double> noise(0, 0.5);  // px
  const auto points = RandomPoints(20, 14, 30);
  auto px = Project(K, truth, points);
  for (auto& p : px) p += Eigen::Vector2d(noise(rng), noise(rng));
  auto r = RegisterPixelPoints(px, points, K);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("[ figures ] PnP landmarks, 20 pairs, sigma 0.5 px: RMSD %.3f px, rotation error %.3f deg, "
              "translation error %.3f mm\n", r->rmsd_px, RotationDistance(r->cam_from_source, truth) * 180 / M_PI,
              TranslationDistance(r->cam_from_source, truth));
  EXPECT_GT(r->rmsd_px, 0.4);  // 2D RMS of 0.5 px per axis is ~0.7 px, less the 6 fitted dof
  EXPECT_LT(r->rmsd_px, 1.0);
  EXPECT_LT(RotationDistance(r->cam_from_source, truth) * 180 / M_PI, 1.0);
  EXPECT_LT(TranslationDistance(r->cam_from_source, truth), 3.0);
}

TEST(PixelPointRegistration, RejectsTooFewNonFiniteCollinearAndBadK) {
  const Eigen::Matrix3d K = TestK();
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 200));
  const auto points = RandomPoints(6, 15, 30);
  const auto px = Project(K, pose, points);
  auto three = RegisterPixelPoints({px[0], px[1], px[2]}, {points[0], points[1], points[2]}, K);
  ASSERT_FALSE(three.ok());
  EXPECT_NE(three.status().message().find("at least 4"), std::string::npos) << three.status().message();
  EXPECT_FALSE(RegisterPixelPoints(px, {points[0], points[1], points[2], points[3]}, K).ok());
  auto bad_px = px;
  bad_px[1].x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(RegisterPixelPoints(bad_px, points, K).ok());
  auto bad_pts = points;
  bad_pts[4].z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(RegisterPixelPoints(px, bad_pts, K).ok());
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {10, 5, 2}, {20, 10, 4}, {-10, -5, -2}, {30, 15, 6}};
  auto collinear = RegisterPixelPoints(Project(K, pose, line), line, K);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.status().message().find("collinear"), std::string::npos);
  Eigen::Matrix3d bad_k = K;
  bad_k(0, 0) = -800;
  EXPECT_FALSE(RegisterPixelPoints(px, points, bad_k).ok());
}

TEST(RegistrationMetrics, FreTreAndMeanVertexError) {
  const std::vector<Eigen::Vector3d> src = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  const Rigid3 shift(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3, 0, 4));
  const std::vector<Eigen::Vector3d> dst = Map(shift, src);
  EXPECT_NEAR(FiducialRegistrationError(src, dst, shift), 0.0, 1e-12);
  EXPECT_NEAR(FiducialRegistrationError(src, dst, Rigid3::Identity()), 5.0, 1e-12);
  EXPECT_THROW(FiducialRegistrationError(src, {dst[0]}, shift), std::invalid_argument);
  // A rotation of 90 degrees about z against the identity moves (10, 0, 0) by 10 * sqrt(2).
  const Rigid3 turn(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())), Eigen::Vector3d::Zero());
  const PointErrors tre = TargetRegistrationError(src, turn, Rigid3::Identity());
  ASSERT_EQ(tre.per_point.size(), 3u);
  EXPECT_NEAR(tre.per_point[0], 0.0, 1e-12);
  EXPECT_NEAR(tre.max, 10 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(tre.mean, 20 * std::sqrt(2.0) / 3, 1e-12);
  EXPECT_NEAR(tre.rms, std::sqrt(2 * 200.0 / 3), 1e-12);
  TriangleMesh mesh;
  for (const auto& p : src) mesh.positions.push_back(p.cast<float>());
  EXPECT_NEAR(MeanVertexError(mesh, shift, Rigid3::Identity()), 5.0, 1e-6);
  EXPECT_NEAR(MeanVertexError(mesh, turn, Rigid3::Identity()), 20 * std::sqrt(2.0) / 3, 1e-5);
  EXPECT_EQ(SummariseErrors({}).max, 0.0);
}

}  // namespace
}  // namespace twinlabel
