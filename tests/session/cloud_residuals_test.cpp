// The Register tab's residual colour map (session/cloud_residuals.h): a cloud made of the twin's own surface is on it
// at the true pose, off it at a shifted pose, and background points stay far at any pose.
#include "session/cloud_residuals.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "assets/synth_kidney.h"

namespace twinlabel {
namespace {

TEST(CloudResiduals, SurfacePointsAreOnTheTwinOnlyAtTheTruePose) {
  const PatientTwin twin = MakePrototypeKidney();
  auto index = TwinSurfaceIndex::Make(twin);
  ASSERT_TRUE(index.ok()) << index.status().message();
  EXPECT_GT((*index)->spacing_mm(), 0.05);
  EXPECT_LT((*index)->spacing_mm(), 2.0);

  const Rigid3 cam_from_twin(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -1, 0.5).normalized())),
                             Eigen::Vector3d(5, -8, 160));
  // Other samples than the index's (another seed): the residual then measures the surface, not the sampling.
  std::vector<Eigen::Vector3d> cloud;
  for (const auto& p : twin.structures.at(0).mesh.SamplePoints(4000, 77)) cloud.push_back(cam_from_twin * p);
  const size_t surface_points = cloud.size();
  for (int i = 0; i < 50; ++i) cloud.push_back(Eigen::Vector3d(-60 + i, 40, 210));  // background behind the organ

  const CloudResidualMap at_truth = ComputeCloudResiduals(cloud, **index, cam_from_twin, 1.0);
  ASSERT_EQ(at_truth.distance_mm.size(), cloud.size());
  EXPECT_LT(at_truth.median_mm, 0.1);
  EXPECT_GT(at_truth.within_fraction, 0.97 * surface_points / cloud.size());
  for (size_t i = surface_points; i < cloud.size(); ++i) EXPECT_GT(at_truth.distance_mm[i], 10.0) << i;

  const Rigid3 shifted(cam_from_twin.rotation, cam_from_twin.translation + Eigen::Vector3d(2.5, -2.5, 2.5));
  const CloudResidualMap off = ComputeCloudResiduals(cloud, **index, shifted, 1.0);
  EXPECT_GT(off.median_mm, 1.0);
  EXPECT_LT(off.within_fraction, 0.6);
  EXPECT_GT(off.p90_mm, off.median_mm);
}

TEST(CloudResiduals, AnEmptyCloudGivesAnEmptyMap) {
  auto index = TwinSurfaceIndex::Make(MakePrototypeKidney(), 2000);
  ASSERT_TRUE(index.ok());
  const CloudResidualMap map = ComputeCloudResiduals({}, **index, Rigid3::Identity());
  EXPECT_TRUE(map.distance_mm.empty());
  EXPECT_EQ(map.within_fraction, 0.0);
}

}  // namespace
}  // namespace twinlabel
