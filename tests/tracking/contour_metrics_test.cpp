// Contour alignment error against analytic answers: a sphere's silhouette is the image of its tangent cone, so the
// projected outline and the distance between two poses' outlines can be computed without rasterising anything.
#include "tracking/contour_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

constexpr double kTumourRadius = 12.0;
const Eigen::Vector3d kTumourCentre(18.0, -6.0, 4.0);  // twin frame, off the organ's centre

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
  tumour.mesh = MakeUvSphere(kTumourRadius, 128, 64);
  for (Eigen::Vector3f& p : tumour.mesh.positions) p += kTumourCentre.cast<float>();
  twin.structures.push_back(tumour);
  return twin;
}

CameraModel MakeCamera(bool distortion) {
  Eigen::Matrix3d K;
  K << 300, 0, 159.5, 0, 300, 127.5, 0, 0, 1;
  std::vector<double> dist;
  if (distortion) dist = {-0.2, 0.05, 0.0005, -0.0008, 0.0};
  return CameraModel::FromK(K, 320, 256, dist).value();
}

Rigid3 TruePose() {
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0.5, 0).normalized())),
                Eigen::Vector3d(-5.0, 3.0, 160.0));
}

// The pose turned by `deg` about an axis through the point `pivot_in_twin` and moved by `shift` (camera frame, mm).
Rigid3 Perturbed(const Rigid3& pose, const Eigen::Vector3d& pivot_in_twin, double deg, const Eigen::Vector3d& axis,
                 const Eigen::Vector3d& shift) {
  const Eigen::Vector3d c = pose * pivot_in_twin;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()));
  const Rigid3 about_c = Rigid3(Eigen::Quaterniond::Identity(), c + shift) * Rigid3(q, Eigen::Vector3d::Zero()) *
                         Rigid3(Eigen::Quaterniond::Identity(), -c);
  return about_c * pose;
}

// The silhouette of the sphere (centre in the camera frame) as `n` pixels: the image of its tangent cone.
std::vector<Eigen::Vector2d> SphereSilhouette(const CameraModel& camera, const Eigen::Vector3d& centre, double radius,
                                              int n, double from = 0.0, double to = 2 * M_PI) {
  const Eigen::Vector3d axis = centre.normalized();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const double alpha = std::asin(radius / centre.norm());
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const double phi = from + (to - from) * i / n;
    const Eigen::Vector3d ray = std::cos(alpha) * axis + std::sin(alpha) * (std::cos(phi) * u + std::sin(phi) * v);
    out.push_back(camera.Project(ray * 100.0));
  }
  return out;
}

double DistanceToPoints(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& dense) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& q : dense) best = std::min(best, (p - q).norm());
  return best;
}

// Directed mean and max distance from samples of `a` to the dense curve `b`.
Eigen::Vector2d Directed(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double sum = 0, worst = 0;
  for (const Eigen::Vector2d& p : a) {
    const double d = DistanceToPoints(p, b);
    sum += d;
    worst = std::max(worst, d);
  }
  return {sum / static_cast<double>(a.size()), worst};
}

TEST(ContourMetrics, AtTheTruePoseTheErrorIsNearZero) {
  const PatientTwin twin = MakeTwin();
  for (bool distortion : {false, true}) {
    const CameraModel camera = MakeCamera(distortion);
    const Rigid3 pose = TruePose();
    // An expert's polygon: 120 clicks on the true outline.
    const std::vector<Eigen::Vector2d> observed = SphereSilhouette(camera, pose * kTumourCentre, kTumourRadius, 120);
    auto e = ContourAlignmentError(camera, twin, "tumour", pose, observed, true);
    ASSERT_TRUE(e.ok()) << e.status().message();
    std::printf("tumour contour error at the true pose (distortion %d): mean %.3f px, Hausdorff %.3f px\n",
                distortion ? 1 : 0, e->mean_px, e->hausdorff_px);
    EXPECT_LT(e->mean_px, 0.1) << "distortion " << distortion;
    EXPECT_LT(e->hausdorff_px, 0.35) << "distortion " << distortion;
    EXPECT_TRUE(e->symmetric);
    EXPECT_GT(e->observed_samples, 100);
    EXPECT_GT(e->projected_samples, 100);
    // The mm figure is the px figure at the tumour's depth.
    EXPECT_NEAR(e->depth_mm, (pose * kTumourCentre).z(), 0.05);
    EXPECT_NEAR(e->mean_mm, e->mean_px * e->depth_mm / 300.0, 1e-12);
  }
}

TEST(ContourMetrics, AtAPoseFiveMmAndFiveDegreesOffItMatchesTheDirectComputation) {
  const PatientTwin twin = MakeTwin();
  const CameraModel camera = MakeCamera(false);
  const Rigid3 truth = TruePose();
  const Rigid3 off = Perturbed(truth, twin.Centroid(), 5.0, Eigen::Vector3d(0.3, 1.0, 0.2),
                               Eigen::Vector3d(3.0, -4.0, 0.0));  // 5 mm, 5 deg
  const std::vector<Eigen::Vector2d> observed = SphereSilhouette(camera, truth * kTumourCentre, kTumourRadius, 120);
  // Direct: the analytic outlines of both poses, densely sampled.
  const std::vector<Eigen::Vector2d> dense_true = SphereSilhouette(camera, truth * kTumourCentre, kTumourRadius, 20000);
  const std::vector<Eigen::Vector2d> dense_off = SphereSilhouette(camera, off * kTumourCentre, kTumourRadius, 20000);
  std::vector<Eigen::Vector2d> off_samples;
  for (size_t i = 0; i < dense_off.size(); i += 20) off_samples.push_back(dense_off[i]);
  const Eigen::Vector2d there = Directed(observed, dense_off);
  const Eigen::Vector2d back = Directed(off_samples, dense_true);
  const double direct_mean = 0.5 * (there.x() + back.x());
  const double direct_hausdorff = std::max(there.y(), back.y());
  ASSERT_GT(direct_mean, 5.0);  // the offset is large compared to the tolerance below

  auto e = ContourAlignmentError(camera, twin, "tumour", off, observed, true);
  ASSERT_TRUE(e.ok()) << e.status().message();
  std::printf("5 mm / 5 deg off: mean %.3f px (direct %.3f), Hausdorff %.3f px (direct %.3f), mean %.3f mm\n",
              e->mean_px, direct_mean, e->hausdorff_px, direct_hausdorff, e->mean_mm);
  EXPECT_NEAR(e->mean_px, direct_mean, 0.1);
  EXPECT_NEAR(e->hausdorff_px, direct_hausdorff, 0.3);
  const double depth = (off * kTumourCentre).z();
  EXPECT_NEAR(e->mean_mm, direct_mean * depth / 300.0, 0.1 * depth / 300.0);

  // An open polyline (a third of the margin) is measured one way only: observed to projected.
  const std::vector<Eigen::Vector2d> part = SphereSilhouette(camera, truth * kTumourCentre, kTumourRadius, 40, 0.0, 2.0);
  auto open = ContourAlignmentError(camera, twin, "tumour", off, part, false);
  ASSERT_TRUE(open.ok()) << open.status().message();
  EXPECT_FALSE(open->symmetric);
  EXPECT_NEAR(open->mean_px, Directed(part, dense_off).x(), 0.1);
  EXPECT_DOUBLE_EQ(open->projected_to_observed_mean_px, 0.0);
}

TEST(ContourMetrics, ImageBorderCutsAreNotCountedAsMisfit) {
  const PatientTwin twin = MakeTwin();
  const CameraModel camera = MakeCamera(false);
  // The organ close and off to the left, so the image's left edge cuts its silhouette.
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-70.0, 0.0, 150.0));
  auto outline = ProjectStructureOutline(camera, twin, 0, pose);
  ASSERT_TRUE(outline.ok()) << outline.status().message();
  ASSERT_EQ(outline->size(), 1u);
  size_t border = 0;
  for (bool b : (*outline)[0].on_border) border += b ? 1 : 0;
  EXPECT_GT(border, 0u);
  for (const Eigen::Vector2d& p : (*outline)[0].points) {
    EXPECT_GE(p.x(), -0.5);
    EXPECT_LE(p.x(), camera.width - 0.5);
  }
  // The visible part of the outline, observed exactly as an open polyline, fits; so does the whole outline closed
  // along the image edge.
  std::vector<Eigen::Vector2d> visible;
  for (size_t i = 0; i < (*outline)[0].points.size(); ++i)
    if (!(*outline)[0].on_border[i]) visible.push_back((*outline)[0].points[i]);
  auto open = ContourAlignmentError(camera, twin, "parenchyma", pose, visible, false);
  ASSERT_TRUE(open.ok()) << open.status().message();
  EXPECT_LT(open->mean_px, 0.05);
  auto closed = ContourAlignmentError(camera, twin, "parenchyma", pose, (*outline)[0].points, true);
  ASSERT_TRUE(closed.ok()) << closed.status().message();
  EXPECT_LT(closed->mean_px, 0.05);
  // Moved 2 mm to the right, the organ's visible rim is off by about 2 * 300 / 150 = 4 px (the border part, which
  // moves along itself, is not counted).
  const Rigid3 moved(Eigen::Quaterniond::Identity(), pose.translation + Eigen::Vector3d(2.0, 0, 0));
  auto shifted = ContourAlignmentError(camera, twin, "parenchyma", moved, (*outline)[0].points, true);
  ASSERT_TRUE(shifted.ok()) << shifted.status().message();
  EXPECT_GT(shifted->projected_to_observed_mean_px, 1.0);
  EXPECT_LT(shifted->hausdorff_px, 6.0);
}

TEST(ContourMetrics, BadInputIsRefusedWithAClearMessage) {
  const PatientTwin twin = MakeTwin();
  const CameraModel camera = MakeCamera(false);
  const Rigid3 pose = TruePose();
  const std::vector<Eigen::Vector2d> observed = SphereSilhouette(camera, pose * kTumourCentre, kTumourRadius, 30);
  auto unknown = ContourAlignmentError(camera, twin, "ureter", pose, observed, true);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("unknown structure 'ureter'"), std::string::npos);
  EXPECT_NE(unknown.status().message().find("parenchyma, tumour"), std::string::npos);
  auto empty = ContourAlignmentError(camera, twin, "tumour", pose, {}, true);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("0 points"), std::string::npos);
  EXPECT_FALSE(ContourAlignmentError(camera, twin, "tumour", pose, {observed[0], observed[1]}, true).ok());
  EXPECT_TRUE(ContourAlignmentError(camera, twin, "tumour", pose, {observed[0], observed[1]}, false).ok());
  std::vector<Eigen::Vector2d> nan = observed;
  nan[3].x() = std::nan("");
  EXPECT_FALSE(ContourAlignmentError(camera, twin, "tumour", pose, nan, true).ok());
  // Behind the camera: not in view.
  const Rigid3 behind(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -200));
  auto hidden = ContourAlignmentError(camera, twin, "tumour", behind, observed, true);
  ASSERT_FALSE(hidden.ok());
  EXPECT_NE(hidden.status().message().find("not in view"), std::string::npos);
  EXPECT_FALSE(ProjectStructureOutline(camera, twin, 5, pose).ok());
}

}  // namespace
}  // namespace twinlabel
