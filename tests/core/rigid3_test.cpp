#include "core/rigid3.h"

#include <gtest/gtest.h>

#include <random>

namespace twinlabel {
namespace {

Rigid3 RandomPose(std::mt19937& rng, double max_t = 200.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-max_t, max_t);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3(q, Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

TEST(Rigid3, ComposeWithInverseIsIdentity) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Rigid3 a = RandomPose(rng);
    EXPECT_TRUE((a * a.Inverse()).IsApprox(Rigid3::Identity(), 1e-12, 1e-9));
    EXPECT_TRUE((a.Inverse() * a).IsApprox(Rigid3::Identity(), 1e-12, 1e-9));
  }
}

TEST(Rigid3, ExpLogRoundTrip) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200; ++i) {
    const Rigid3 a = RandomPose(rng);
    EXPECT_TRUE(Rigid3::Exp(a.Log()).IsApprox(a, 1e-9, 1e-7)) << i;
  }
}

TEST(Rigid3, ComposeMatchesMatrices) {
  std::mt19937 rng(3);
  const Rigid3 c_from_b = RandomPose(rng), b_from_a = RandomPose(rng);
  const Eigen::Matrix4d m = c_from_b.ToMatrix4() * b_from_a.ToMatrix4();
  EXPECT_TRUE((c_from_b * b_from_a).IsApprox(Rigid3::FromMatrix4(m), 1e-12, 1e-9));
  const Eigen::Vector3d p(1, 2, 3);
  EXPECT_LT(((c_from_b * b_from_a) * p - c_from_b * (b_from_a * p)).norm(), 1e-9);
}

TEST(Rigid3, InterpolationEndpointsAndMidpoint) {
  std::mt19937 rng(4);
  for (int i = 0; i < 50; ++i) {
    const Rigid3 a = RandomPose(rng), b = RandomPose(rng);
    EXPECT_TRUE(Interpolate(a, b, 0.0).IsApprox(a, 1e-9, 1e-9));
    EXPECT_TRUE(Interpolate(a, b, 1.0).IsApprox(b, 1e-9, 1e-9));
    EXPECT_TRUE(InterpolateScrew(a, b, 0.0).IsApprox(a, 1e-9, 1e-7));
    EXPECT_TRUE(InterpolateScrew(a, b, 1.0).IsApprox(b, 1e-7, 1e-6));
    const Rigid3 m = Interpolate(a, b, 0.5);
    EXPECT_NEAR(RotationDistance(a, m), RotationDistance(m, b), 1e-9);
  }
}

TEST(Rigid3, RowMajorRoundTrip) {
  std::mt19937 rng(5);
  const Rigid3 a = RandomPose(rng);
  const auto r = a.RotationRowMajor();
  EXPECT_NEAR(r[1], a.RotationMatrix()(0, 1), 1e-15);
  EXPECT_TRUE(Rigid3::FromRowMajor(r, a.translation).IsApprox(a, 1e-12, 1e-12));
}

TEST(Rigid3, RejectsReflection) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(2, 2) = -1;
  EXPECT_THROW(Rigid3(m, Eigen::Vector3d::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace twinlabel
