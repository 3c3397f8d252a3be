#include "tracking/icp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <random>

#include "assets/mesh_io.h"
#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

std::vector<Eigen::Vector3d> KidneyLikeCloud(size_t n, uint32_t seed) {
  // An ellipsoid surface with a bump: no rotational symmetry.
  TriangleMesh m = MakeEllipsoid(Eigen::Vector3d(55, 30, 15), 12);
  for (auto& p : m.positions)
    if (p.x() > 30) p.z() += 0.3f * (p.x() - 30);
  return m.SamplePoints(n, seed);
}

Rigid3 Offset(double deg, Eigen::Vector3d axis, Eigen::Vector3d t) {
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())), t);
}

class IcpMethods : public ::testing::TestWithParam<IcpMethod> {};

TEST_P(IcpMethods, RecoversAKnownTransformFromAnOffsetStart) {
  const auto target = KidneyLikeCloud(3000, 1);
  const Rigid3 truth = Offset(8, {1, 2, 3}, {4, -3, 2});
  std::vector<Eigen::Vector3d> source;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  for (const auto& q : KidneyLikeCloud(2000, 2))  // other samples of the same surface
    source.push_back(truth.Inverse() * q + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  IcpOptions o;
  o.method = GetParam();
  o.max_correspondence_mm = 15;
  o.max_iterations = 100;
  auto r = RegisterIcp(source, target, Rigid3::Identity(), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_LT(RotationDistance(r->target_from_source, truth) * 180 / M_PI, 0.3);
  EXPECT_LT(TranslationDistance(r->target_from_source, truth), 0.3);
  // Source and target are different samplings (~2 mm apart), so even the exact pose leaves ~1.2 mm RMS.
  EXPECT_LT(r->rmse, 1.5);
  EXPECT_GT(r->fitness, 0.99);
}

INSTANTIATE_TEST_SUITE_P(All, IcpMethods,
                         ::testing::Values(IcpMethod::kPointToPoint, IcpMethod::kPointToPlane, IcpMethod::kSymmetric));

TEST(Icp, TrimmingIgnoresOutliersAndPartialOverlapWorks) {
  const auto target = KidneyLikeCloud(3000, 3);
  const Rigid3 truth = Offset(5, {0, 1, 0}, {2, 1, -1});
  std::vector<Eigen::Vector3d> source;
  for (const auto& q : KidneyLikeCloud(2000, 4))
    if (q.x() > -20) source.push_back(truth.Inverse() * q);  // a partial view
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-60, 60);
  for (int i = 0; i < 150; ++i) source.emplace_back(u(rng), u(rng), u(rng));  // clutter
  IcpOptions o;
  o.max_correspondence_mm = 8;
  o.trim_fraction = 0.85;
  o.multi_scale = true;
  auto r = RegisterIcp(source, target, Rigid3::Identity(), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_LT(RotationDistance(r->target_from_source, truth) * 180 / M_PI, 0.5);
  EXPECT_LT(TranslationDistance(r->target_from_source, truth), 0.5);
}

TEST(Icp, RealBunnyRoundTrip) {
  const std::string path = std::string(TWINLABEL_SHARED_DATA_DIR) + "/stanford-bunny/bunny_opencv_viz.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "needs ../shared/data/stanford-bunny";
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  std::vector<Eigen::Vector3d> target;
  for (const auto& p : mesh->positions) target.push_back(p.cast<double>());
  const double scale = mesh->Bounds().Diagonal();
  const Rigid3 truth = Offset(6, {1, 0, 1}, Eigen::Vector3d(0.02, -0.01, 0.015) * scale);
  std::vector<Eigen::Vector3d> source;
  for (const auto& q : target) source.push_back(truth.Inverse() * q);
  IcpOptions o;
  o.max_correspondence_mm = 0.1 * scale;
  auto r = RegisterIcp(source, target, Rigid3::Identity(), o);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(RotationDistance(r->target_from_source, truth) * 180 / M_PI, 0.1);
  EXPECT_LT(TranslationDistance(r->target_from_source, truth), 1e-3 * scale);
}

// The final fit ICP reports must use each point's exact nearest target, although most searches are skipped once the
// pose settles (a point whose motion cannot have changed its nearest target keeps it): compare with brute force.
TEST(Icp, ReportedFitUsesTheExactNearestTargets) {
  const auto target = KidneyLikeCloud(3000, 21);
  const Rigid3 truth = Offset(6, {2, -1, 1}, {3, 2, -2});
  std::vector<Eigen::Vector3d> source;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.3);
  for (const auto& q : KidneyLikeCloud(2500, 22))
    source.push_back(truth.Inverse() * q + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  for (IcpMethod method : {IcpMethod::kPointToPoint, IcpMethod::kPointToPlane, IcpMethod::kSymmetric}) {
    IcpOptions o;
    o.method = method;
    o.max_correspondence_mm = 2.0;  // small enough that some points have no target and some pairs change late
    o.max_iterations = 40;
    o.min_rotation_step = o.min_translation_step = 0;  // all 40: the late ones move by micrometres
    o.multi_scale = true;
    auto r = RegisterIcp(source, target, Rigid3::Identity(), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    double sum = 0;
    size_t inliers = 0;
    for (const auto& p : source) {
      const Eigen::Vector3d m = r->target_from_source * p;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& q : target) best = std::min(best, (m - q).squaredNorm());
      if (best <= o.max_correspondence_mm * o.max_correspondence_mm) sum += best, ++inliers;
    }
    ASSERT_GT(inliers, source.size() / 2);
    EXPECT_EQ(r->fitness, static_cast<double>(inliers) / source.size());
    EXPECT_NEAR(r->rmse, std::sqrt(sum / inliers), 1e-9);
  }
}

// Large clouds search their correspondences on several threads; the result must be the same bit for bit.
TEST(Icp, ResultDoesNotDependOnTheThreadCount) {
  const auto target = KidneyLikeCloud(12000, 31);
  const Rigid3 truth = Offset(7, {1, 1, -2}, {-2, 4, 1});
  std::vector<Eigen::Vector3d> source;
  for (const auto& q : KidneyLikeCloud(9000, 32)) source.push_back(truth.Inverse() * q);
  for (IcpMethod method : {IcpMethod::kPointToPlane, IcpMethod::kSymmetric}) {
    std::vector<IcpResult> results;
    for (int threads : {1, 2, 3, 0}) {
      IcpOptions o;
      o.method = method;
      o.max_correspondence_mm = 10;
      o.trim_fraction = 0.9;
      o.threads = threads;
      auto r = RegisterIcp(source, target, Rigid3::Identity(), o);
      ASSERT_TRUE(r.ok()) << r.status().message();
      results.push_back(*r);
    }
    EXPECT_LT(RotationDistance(results[0].target_from_source, truth) * 180 / M_PI, 0.2);
    for (size_t k = 1; k < results.size(); ++k) {
      EXPECT_EQ(results[k].target_from_source.ToMatrix4(), results[0].target_from_source.ToMatrix4()) << k;
      EXPECT_EQ(results[k].rmse, results[0].rmse);
      EXPECT_EQ(results[k].iterations, results[0].iterations);
    }
  }
}

TEST(Icp, BadInputsGiveMessages) {
  IcpOptions o;
  EXPECT_FALSE(RegisterIcp({}, KidneyLikeCloud(10, 1), Rigid3::Identity(), o).ok());
  const auto far = KidneyLikeCloud(200, 1);
  std::vector<Eigen::Vector3d> shifted;
  for (const auto& p : far) shifted.push_back(p + Eigen::Vector3d(500, 0, 0));
  auto r = RegisterIcp(shifted, far, Rigid3::Identity(), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("initial pose"), std::string::npos);
  o.trim_fraction = 0;
  EXPECT_FALSE(RegisterIcp(far, far, Rigid3::Identity(), o).ok());
  o = IcpOptions();
  o.threads = -1;
  EXPECT_FALSE(RegisterIcp(far, far, Rigid3::Identity(), o).ok());
}

}  // namespace
}  // namespace twinlabel
