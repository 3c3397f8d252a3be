#include "tracking/global_registration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "core/mesh_primitives.h"
#include "tests/tracking/partial_surface.h"
#include "tracking/fpfh_features.h"
#include "tracking/icp.h"
#include "tracking/outlier_filter.h"
#include "tracking/registration_metrics.h"
#include "tracking/voxel_downsample.h"

namespace twinlabel {
namespace {

TriangleMesh Parenchyma() {
  const PatientTwin twin = MakePrototypeKidney();
  return twin.structures.at(0).mesh;
}

// True when the estimate is within 3 degrees and 3 mm of the truth (the wrong answers are tens of degrees off).
bool Success(const Rigid3& estimate, const Rigid3& truth) {
  return RotationDistance(estimate, truth) < 3 * M_PI / 180 && TranslationDistance(estimate, truth) < 3.0;
}

TEST(VoxelDownsample, OnePointPerVoxelAtTheMean) {
  const std::vector<Eigen::Vector3d> pts = {{0.1, 0.1, 0.1}, {0.3, 0.5, 0.1}, {1.5, 0.2, 0.2}, {-0.5, 0, 0}};
  const auto ds = VoxelDownsample(pts, 1.0, {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, 1, 0}});
  ASSERT_EQ(ds.points.size(), 3u);
  EXPECT_TRUE(ds.points[0].isApprox(Eigen::Vector3d(0.2, 0.3, 0.1)));
  EXPECT_TRUE(ds.points[1].isApprox(Eigen::Vector3d(1.5, 0.2, 0.2)));
  EXPECT_TRUE(ds.points[2].isApprox(Eigen::Vector3d(-0.5, 0, 0)));
  EXPECT_NEAR(ds.normals[0].norm(), 1.0, 1e-12);  // opposite normals in one voxel are aligned, not cancelled
  EXPECT_THROW(VoxelDownsample(pts, 0.0), std::invalid_argument);
}

TEST(Fpfh, InvariantToRigidMotionAndDistinguishesCurvature) {
  TriangleMesh kidney = Parenchyma();
  const auto pts = VoxelDownsample(kidney.SamplePoints(8000, 3), 3.0).points;
  std::mt19937 rng(1);
  const Rigid3 pose = testing::RandomPose(rng, 50);
  std::vector<Eigen::Vector3d> moved;
  for (const auto& p : pts) moved.push_back(pose * p);
  FpfhOptions o;
  o.radius_mm = 15;
  const auto f = ComputeFpfh(pts, EstimateNormals(pts), o);
  const auto g = ComputeFpfh(moved, EstimateNormals(moved), o);
  ASSERT_EQ(f.size(), pts.size());
  double max_diff = 0, mean_spread = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    ASSERT_TRUE(IsValidFeature(f[i]));
    for (size_t b = 0; b < 33; ++b) max_diff = std::max(max_diff, static_cast<double>(std::abs(f[i][b] - g[i][b])));
    double d = 0;
    for (size_t b = 0; b < 33; ++b) d += std::abs(f[i][b] - f[(i * 7919) % f.size()][b]);
    mean_spread += d / f.size();
  }
  EXPECT_LT(max_diff, 0.05);     // the same point after a rigid motion: the same histogram (float rounding)
  EXPECT_GT(mean_spread, 20.0);  // different points of the kidney: clearly different histograms
  // The angles of a pair do not depend on the order of its points.
  const Eigen::Vector3d a(0, 0, 0), b(10, 2, 1), na = Eigen::Vector3d(0.1, 0, 1).normalized(),
                        nb = Eigen::Vector3d(-0.3, 0.2, 1).normalized();
  EXPECT_TRUE(PairFeature(a, na, b, nb).isApprox(PairFeature(b, nb, a, na), 1e-12));
}

TEST(GlobalRegistration, PartialKidneySurfaceFromRandomRotations) {
  const TriangleMesh kidney = Parenchyma();
  const std::vector<Eigen::Vector3d> target = kidney.SamplePoints(10000, 101);
  std::mt19937 rng(2024);
  const int starts = 24;
  int ok = 0;
  std::vector<double> times_ms;
  double worst_ok_mve = 0;
  for (int trial = 0; trial < starts; ++trial) {
    const Rigid3 source_from_model = testing::RandomPose(rng, 80);
    // About 10k points of the half of the kidney facing a random viewer, with 0.1 mm noise.
    const auto source = testing::PartialView(kidney, 20000, 500 + trial, testing::RandomDirection(rng),
                                             source_from_model, 0.1);
    const Rigid3 truth = source_from_model.Inverse();  // target (model) from source
    GlobalRegistrationOptions o;
    o.seed = static_cast<uint32_t>(trial + 1);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = RegisterGlobal(source, target, o);
    times_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ASSERT_TRUE(r.ok()) << r.status().message();
    if (Success(r->target_from_source, truth)) {
      ++ok;
      worst_ok_mve = std::max(worst_ok_mve, MeanVertexError(kidney, r->target_from_source * source_from_model,
                                                            Rigid3::Identity()));
      EXPECT_GT(r->fitness, 0.95);
    } else {
      std::printf("  start %d failed: %.1f deg, %.1f mm off (fitness %.3f, rmse %.2f)\n", trial,
                  RotationDistance(r->target_from_source, truth) * 180 / M_PI,
                  TranslationDistance(r->target_from_source, truth), r->fitness, r->rmse);
    }
  }
  std::sort(times_ms.begin(), times_ms.end());
  std::printf("[ figures ] global registration, partial kidney (~10k source / 10k target points): %d/%d starts "
              "succeeded (%.0f %%), median %.0f ms, max %.0f ms, worst mean-vertex error of a success %.2f mm\n",
              ok, starts, 100.0 * ok / starts, times_ms[times_ms.size() / 2], times_ms.back(), worst_ok_mve);
  EXPECT_GE(ok, static_cast<int>(std::ceil(0.9 * starts)));
  EXPECT_LT(worst_ok_mve, 1.0);
}

TEST(GlobalRegistration, FullModelOntoAPartialViewIsSolvedTheOtherWayRound) {
  const TriangleMesh kidney = Parenchyma();
  const std::vector<Eigen::Vector3d> model = kidney.SamplePoints(8000, 202);
  std::mt19937 rng(99);
  const int starts = 8;
  int ok = 0;
  for (int trial = 0; trial < starts; ++trial) {
    const Rigid3 view_from_model = testing::RandomPose(rng, 80);
    const auto view = testing::PartialView(kidney, 16000, 700 + trial, testing::RandomDirection(rng), view_from_model,
                                           0.2);
    GlobalRegistrationOptions o;
    o.seed = static_cast<uint32_t>(trial + 1);
    auto r = RegisterGlobal(model, view, o);  // target_from_source = view_from_model
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(r->swapped);
    if (Success(r->target_from_source, view_from_model)) {
      ++ok;
      // Fitness is measured model -> view: about the visible fraction of the model.
      EXPECT_GT(r->fitness, 0.3);
      EXPECT_LT(r->fitness, 0.8);
    }
  }
  std::printf("[ figures ] global registration, full kidney model onto a partial view: %d/%d starts succeeded\n", ok,
              starts);
  EXPECT_GE(ok, starts - 1);
}

TEST(OutlierFilter, DropsIsolatedPointsAndKeepsTheSurface) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) pts.emplace_back(i, j, 0);  // a 1 mm grid
  pts.emplace_back(10, 10, 30);
  pts.emplace_back(-40, 0, 0);
  const auto kept = RemoveSparsePoints(pts, 2.5, 6);
  EXPECT_EQ(kept.size(), 400u);  // even a corner has 7 others within 2.5 mm
  EXPECT_TRUE(std::none_of(kept.begin(), kept.end(), [](const Eigen::Vector3d& p) { return p.z() != 0; }));
  EXPECT_EQ(RemoveSparsePoints(pts, 2.5, 8).size(), 396u);  // but not 8: the 4 corners go
  EXPECT_EQ(RemoveSparsePoints(pts, 2.5, 0).size(), pts.size());
  EXPECT_THROW(RemoveSparsePoints(pts, 0.0, 6), std::invalid_argument);
}

TEST(GlobalRegistration, ToleratesScatteredOutliersInThePartialView) {
  const TriangleMesh kidney = Parenchyma();
  const std::vector<Eigen::Vector3d> target = kidney.SamplePoints(10000, 303);
  std::mt19937 rng(31);
  const int starts = 10;
  int ok = 0;
  for (int trial = 0; trial < starts; ++trial) {
    const Rigid3 source_from_model = testing::RandomPose(rng, 80);
    auto source = testing::PartialView(kidney, 20000, 800 + trial, testing::RandomDirection(rng), source_from_model,
                                       0.1);
    testing::AddClutter(&source, 0.1, rng);  // 10 % more points scattered around the view
    GlobalRegistrationOptions o;
    o.seed = static_cast<uint32_t>(trial + 1);
    auto r = RegisterGlobal(source, target, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    if (Success(r->target_from_source, source_from_model.Inverse())) ++ok;
  }
  std::printf("[ figures ] global registration, partial kidney with 10 %% scattered outliers: %d/%d starts "
              "succeeded\n", ok, starts);
  EXPECT_GE(ok, starts - 1);
}

TEST(GlobalRegistration, DeterministicForASeedAndReportsItsWork) {
  const TriangleMesh kidney = Parenchyma();
  const auto target = kidney.SamplePoints(4000, 7);
  std::mt19937 rng(5);
  const Rigid3 source_from_model = testing::RandomPose(rng, 50);
  const auto source = testing::PartialView(kidney, 6000, 8, Eigen::Vector3d(0, 0, 1), source_from_model, 0.1);
  GlobalRegistrationOptions o;
  o.seed = 42;
  auto a = RegisterGlobal(source, target, o);
  auto b = RegisterGlobal(source, target, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->target_from_source.IsApprox(b->target_from_source, 0, 0));
  EXPECT_EQ(a->ransac_iterations, b->ransac_iterations);
  EXPECT_TRUE(Success(a->target_from_source, source_from_model.Inverse()));
  EXPECT_GT(a->voxel_mm, 2.0);
  EXPECT_LT(a->voxel_mm, 4.0);
  EXPECT_LT(a->source_samples, source.size());
  EXPECT_GT(a->ransac_inliers, 3u);
  EXPECT_LE(a->ransac_inliers, a->correspondences);
  EXPECT_GT(a->timing.total_ms, 0.0);
}

TEST(GlobalRegistration, BadInputsGiveMessages) {
  const std::vector<Eigen::Vector3d> few = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_FALSE(RegisterGlobal(few, few).ok());
  const auto cloud = Parenchyma().SamplePoints(2000, 3);
  GlobalRegistrationOptions o;
  o.voxel_mm = 500;  // everything in a handful of voxels
  auto r = RegisterGlobal(cloud, cloud, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("--voxel"), std::string::npos) << r.status().message();
  o.voxel_mm = -1;
  EXPECT_FALSE(RegisterGlobal(cloud, cloud, o).ok());
}

TEST(GlobalRegistration, RealBunnyPartialViews) {
  const std::string path = std::string(TWINLABEL_SHARED_DATA_DIR) + "/stanford-bunny/bunny_opencv_viz.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "needs ../shared/data/stanford-bunny (" << path << ")";
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  // The file is in metres; work in mm as the rest of the project does.
  mesh->Scale(1000.0);
  const auto target = mesh->SamplePoints(10000, 1);
  const double diag = mesh->Bounds().Diagonal();
  std::mt19937 rng(77);
  const int starts = 10;
  int ok = 0;
  for (int trial = 0; trial < starts; ++trial) {
    const Rigid3 source_from_model = testing::RandomPose(rng, 100);
    const auto source = testing::PartialView(*mesh, 16000, 900 + trial, testing::RandomDirection(rng),
                                             source_from_model, 0.1);
    GlobalRegistrationOptions o;
    o.seed = static_cast<uint32_t>(trial + 1);
    auto r = RegisterGlobal(source, target, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Rigid3 truth = source_from_model.Inverse();
    if (RotationDistance(r->target_from_source, truth) < 3 * M_PI / 180 &&
        TranslationDistance(r->target_from_source, truth) < 0.02 * diag)
      ++ok;
  }
  std::printf("[ figures ] global registration, real Stanford bunny partial views: %d/%d starts succeeded\n", ok,
              starts);
  EXPECT_GE(ok, 8);
}

TEST(OutlierFilter, LargestClusterKeepsTheSurfaceAndDropsWhatLiesBehindADepthStep) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) pts.emplace_back(i, j, 0);  // the organ: a 1 mm grid
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j) pts.emplace_back(i + 25, j + 35, 8);  // background beside and behind its rim
  pts.emplace_back(50, 50, 50);
  const std::vector<bool> keep = LargestClusterFlags(pts, 1.5);
  ASSERT_EQ(keep.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(keep[i], pts[i].z() == 0) << i;
  // Linked across the 8 mm step when the link is longer than the step.
  const std::vector<bool> linked = LargestClusterFlags(pts, 12.0);
  EXPECT_EQ(std::count(linked.begin(), linked.end(), true), 1100);
  EXPECT_TRUE(LargestClusterFlags({}, 1.0).empty());
  EXPECT_THROW(LargestClusterFlags(pts, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace twinlabel
