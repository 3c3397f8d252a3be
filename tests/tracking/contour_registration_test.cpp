// Contour-guided registration from 5 mm / 5 deg off, to the organ's outline and the tumour's analytic silhouette.
#include "tracking/contour_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "core/mesh_primitives.h"
#include "tests/tracking/tracking_scene.h"

namespace twinlabel {
namespace {

const Eigen::Vector3d kTumourCentre(18.0, -6.0, 14.0);
constexpr double kTumourRadius = 9.0;

PatientTwin MakeTwin() {
  PatientTwin twin;
  TwinStructure organ;
  organ.name = "parenchyma";
  organ.role = StructureRole::kParenchyma;
  organ.mesh = MakeEllipsoid(Eigen::Vector3d(40.0, 26.0, 20.0), 16);
  twin.structures.push_back(organ);
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeUvSphere(kTumourRadius, 64, 32);
  for (Eigen::Vector3f& p : tumour.mesh.positions) p += kTumourCentre.cast<float>();
  twin.structures.push_back(tumour);
  return twin;
}

std::vector<Eigen::Vector2d> SphereSilhouette(const CameraModel& camera, const Eigen::Vector3d& centre, double radius,
                                              int n) {
  const Eigen::Vector3d axis = centre.normalized();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const double alpha = std::asin(radius / centre.norm());
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * i / n;
    out.push_back(camera.Project(100.0 * (std::cos(alpha) * axis + std::sin(alpha) * (std::cos(phi) * u + std::sin(phi) * v))));
  }
  return out;
}

TEST(ContourRegistration, FromFiveMmAndFiveDegreesOffItEndsWithinOneAndAHalfMm) {
  const PatientTwin twin = MakeTwin();
  Eigen::Matrix3d K;
  K << 300, 0, 159.5, 0, 300, 127.5, 0, 0, 1;
  const CameraModel camera = CameraModel::FromK(K, 320, 256, {-0.15, 0.03, 0.0, 0.0, 0.0}).value();
  const Rigid3 truth(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 0.4, 0.2).normalized())),
                     Eigen::Vector3d(-4.0, 2.0, 150.0));
  // Observed: the organ's outline (rendered finer than the registration renders it) and the tumour's true outline.
  ContourMetricsOptions fine;
  fine.supersample = 8;
  auto organ = ProjectStructureOutline(camera, twin, 0, truth, fine);
  ASSERT_TRUE(organ.ok() && !organ->empty());
  std::vector<StructureContour> observed = {
      {"parenchyma", (*organ)[0].points, true},
      {"tumour", SphereSilhouette(camera, truth * kTumourCentre, kTumourRadius, 90), true}};

  const Eigen::Vector3d c = twin.Centroid();
  int k = 0;
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0.3), Eigen::Vector3d(0.2, 0.3, 1)}) {
    const Eigen::Vector3d shift = 5.0 * Eigen::Vector3d(k == 0 ? 1 : 0, k == 1 ? 1 : 0.6, k == 2 ? 1 : 0.0).normalized();
    const Eigen::Vector3d c_cam = truth * c;
    const Rigid3 start = Rigid3(Eigen::Quaterniond::Identity(), c_cam + shift) *
                         Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * M_PI / 180, axis.normalized())),
                                Eigen::Vector3d::Zero()) *
                         Rigid3(Eigen::Quaterniond::Identity(), -c_cam) * truth;
    const double before = testing::VertexError(twin, start, truth).x();
    auto r = RegisterToContours(camera, twin, start, observed);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double after = testing::VertexError(twin, r->cam_from_twin, truth).x();
    std::printf("start %d: vertex error %.2f -> %.2f mm, contour %.2f -> %.2f px, %d rounds\n", k, before, after,
                r->mean_px_before, r->mean_px, r->rounds);
    EXPECT_GT(before, 4.0);
    EXPECT_LE(after, 0.5) << "start " << k;  // the issue asks for <= 1.5 mm
    EXPECT_LT(r->mean_px, 0.5 * r->mean_px_before);
    ++k;
  }
  EXPECT_FALSE(RegisterToContours(camera, twin, truth, {{"spleen", observed[0].points_px, true}}).ok());
  EXPECT_FALSE(RegisterToContours(camera, twin, truth, {}).ok());
}

}  // namespace
}  // namespace twinlabel
