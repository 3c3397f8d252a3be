#include "session/manipulation.h"

#include <gtest/gtest.h>

#include <random>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

CameraModel TestCamera() {
  return *CameraModel::FromK((Eigen::Matrix3d() << 500, 0, 319.5, 0, 510, 255.5, 0, 0, 1).finished(), 640, 512);
}

PatientTwin SphereTwin(double radius) {
  PatientTwin twin;
  TwinStructure s;
  s.name = "ball";
  s.mesh = MakeUvSphere(radius, 48, 24);
  twin.structures.push_back(s);
  return twin;
}

TEST(Manipulation, ModifierScales) {
  EXPECT_DOUBLE_EQ(ModifierScale(false, false), 1.0);
  EXPECT_DOUBLE_EQ(ModifierScale(true, false), 0.1);
  EXPECT_DOUBLE_EQ(ModifierScale(false, true), 10.0);
}

TEST(Manipulation, ArcballCarriesTheGrabbedSpherePoint) {
  const Eigen::Vector2d center(320, 256), from(350, 240), to(290, 300);
  const double radius = 150;
  const Eigen::Quaterniond q = ArcballRotation(from, to, center, radius);
  const Eigen::Vector3d a = ArcballVector(from, center, radius), b = ArcballVector(to, center, radius);
  EXPECT_NEAR((q * a - b).norm(), 0.0, 1e-12);
  EXPECT_LT(a.z(), 0.0);  // the visible side of the ball faces the camera
  // Dragging right rotates about the camera's y axis (down) so the front moves right.
  const Eigen::Quaterniond r = ArcballRotation(center, center + Eigen::Vector2d(30, 0), center, radius);
  const Eigen::AngleAxisd aa(r);
  EXPECT_NEAR(std::abs(aa.axis().y()), 1.0, 1e-9);
  EXPECT_NEAR(aa.angle(), std::asin(30.0 / radius), 1e-9);
  // Fine modifier: a tenth of the angle about the same axis.
  const Eigen::AngleAxisd fine(ArcballRotation(center, center + Eigen::Vector2d(30, 0), center, radius, 0.1));
  EXPECT_NEAR(fine.angle(), 0.1 * aa.angle(), 1e-9);
}

TEST(Manipulation, RotationAboutCentroidKeepsTheCentroid) {
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())), Eigen::Vector3d(4, -2, 180));
  const Eigen::Vector3d pivot(12, 3, -5);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()));
  const Rigid3 out = RotateAboutPivot(pose, q, pivot);
  EXPECT_NEAR((out * pivot - pose * pivot).norm(), 0.0, 1e-9);
  EXPECT_NEAR(RotationDistance(pose, out), 0.7, 1e-9);
}

TEST(Manipulation, TranslationKeepsGrabbedPointUnderCursor) {
  const CameraModel cam = TestCamera();
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY())), Eigen::Vector3d(-8, 6, 220));
  const Eigen::Vector3d grabbed(15, -4, 9);
  const Eigen::Vector2d target(401.25, 187.5);
  const Rigid3 out = TranslateInImagePlane(pose, cam, grabbed, target);
  const Eigen::Vector3d p_before = pose * grabbed, p_after = out * grabbed;
  EXPECT_NEAR((cam.ProjectPinhole(p_after) - target).norm(), 0.0, 1e-9);
  EXPECT_NEAR(p_after.z(), p_before.z(), 1e-9);
  EXPECT_TRUE(out.rotation.isApprox(pose.rotation));
}

TEST(Manipulation, MoveAlongRayKeepsPixelAndClampsDepth) {
  const CameraModel cam = TestCamera();
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(20, 10, 200));
  const Eigen::Vector3d point(1, 2, 3);
  const Rigid3 out = MoveAlongRay(pose, point, 50.0);
  EXPECT_NEAR((cam.ProjectPinhole(out * point) - cam.ProjectPinhole(pose * point)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((out * point).norm() - (pose * point).norm(), 50.0, 1e-9);
  const Rigid3 clamped = MoveAlongRay(pose, point, -1000.0, 5.0);
  EXPECT_NEAR((clamped * point).z(), 5.0, 1e-9);
}

TEST(Manipulation, EulerRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-170, 170), pitch(-85, 85);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d abc(angle(rng), pitch(rng), angle(rng));
    const Eigen::Quaterniond q = RotationFromEulerDegrees(abc);
    EXPECT_NEAR((EulerDegreesFromRotation(q) - abc).norm(), 0.0, 1e-7);
  }
  // Rx(90) takes y to z.
  const Eigen::Quaterniond rx = RotationFromEulerDegrees({90, 0, 0});
  EXPECT_NEAR((rx * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(Manipulation, PickHitsTheNearSideOfTheBall) {
  const CameraModel cam = TestCamera();
  const PatientTwin twin = SphereTwin(30.0);
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 200));
  const auto hit = PickTwin(twin, pose, cam, Eigen::Vector2d(cam.cx, cam.cy));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point_in_cam.z(), 170.0, 0.5);  // polygonal sphere: within the facet sag
  EXPECT_EQ(hit->structure, 0);
  EXPECT_NEAR(cam.ProjectPinhole(hit->point_in_cam).x(), cam.cx, 1e-6);
  // A pixel far outside misses.
  EXPECT_FALSE(PickTwin(twin, pose, cam, Eigen::Vector2d(5, 5)).has_value());
  // A hidden structure is not picked.
  PatientTwin hidden = twin;
  hidden.structures[0].visible = false;
  EXPECT_FALSE(PickTwin(hidden, pose, cam, Eigen::Vector2d(cam.cx, cam.cy)).has_value());
}

TEST(Manipulation, FitViewCentresTheTwin) {
  const CameraModel cam = TestCamera();
  PatientTwin twin = SphereTwin(40.0);
  for (auto& p : twin.structures[0].mesh.positions) p += Eigen::Vector3f(100, -50, 30);
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0, 0, 50));
  const Rigid3 fitted = FitView(twin, pose, cam, 0.5);
  const Eigen::Vector2d c = cam.ProjectPinhole(fitted * twin.Bounds().Center());
  EXPECT_NEAR(c.x(), 319.5, 0.5);  // a sphere's box centre projects near the image centre
  EXPECT_NEAR(c.y(), 255.5, 0.5);
  EXPECT_TRUE(fitted.rotation.isApprox(pose.rotation));
  EXPECT_GT((fitted * twin.Bounds().Center()).z(), 80.0);
}

}  // namespace
}  // namespace twinlabel
