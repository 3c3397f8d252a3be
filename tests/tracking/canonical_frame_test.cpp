// Canonical frame of kidney meshes: the procedural kidneys (truth known: superior +x, hilum -y in the twin frame),
// the real kidney of ../shared/data (long axis, hilum on the concave side) and degenerate meshes.
#include "tracking/canonical_frame.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"

namespace twinlabel {
namespace {

constexpr double kPi = 3.14159265358979323846;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

const TriangleMesh& Parenchyma(const PatientTwin& twin) { return twin.structures[twin.FindRole(StructureRole::kParenchyma)].mesh; }

TEST(CanonicalFrame, PrototypeAxesMatchTheGeneratorsAnatomy) {
  const PatientTwin proto = MakePrototypeKidney();
  auto frame = ComputeCanonicalFrame(Parenchyma(proto));
  ASSERT_TRUE(frame.ok()) << frame.status().message();
  EXPECT_TRUE(frame->volume_weighted);
  EXPECT_LT(frame->origin.norm(), 0.05);  // the twin origin is the parenchyma's centroid
  const double z_err = AngleDeg(frame->axes.col(2), Eigen::Vector3d::UnitX());
  const double x_err = AngleDeg(frame->axes.col(0), -Eigen::Vector3d::UnitY());
  EXPECT_LT(z_err, 2.0);
  EXPECT_LT(x_err, 2.0);
  EXPECT_NEAR(frame->axes.determinant(), 1.0, 1e-9);
  EXPECT_GT(frame->hilum_concavity, 0.0);
  EXPECT_GT(frame->pole_width_ratio, 1.0);
  std::printf("[ figures ] prototype frame: Z %.2f deg from +x (superior), X %.2f deg from -y (hilum), "
              "pole width ratio %.3f\n", z_err, x_err, frame->pole_width_ratio);
  // The canonical frame follows the mesh under a rigid motion.
  const Rigid3 moved(Eigen::Quaterniond(Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized())),
                     Eigen::Vector3d(40, -25, 300));
  TriangleMesh copy = Parenchyma(proto);
  for (auto& p : copy.positions) p = (moved * p.cast<double>()).cast<float>();
  auto moved_frame = ComputeCanonicalFrame(copy);
  ASSERT_TRUE(moved_frame.ok());
  const Rigid3 expected = frame->CanonicalFromMesh() * moved.Inverse();
  EXPECT_LT(RotationDistance(expected, moved_frame->CanonicalFromMesh()) * 180 / kPi, 0.5);
  EXPECT_LT(TranslationDistance(expected, moved_frame->CanonicalFromMesh()), 0.05);
}

TEST(CanonicalFrame, SyntheticPatientsPoleAndHilum) {
  int right_pole = 0, right_hilum = 0;
  double worst_long = 0;
  const int n = 8;
  for (uint32_t seed = 1; seed <= n; ++seed) {
    SynthKidneyOptions o;
    o.seed = seed;
    o.parenchyma_subdivisions = 4;
    const SynthKidney k = MakeSynthKidney(o);
    auto frame = ComputeCanonicalFrame(Parenchyma(k.twin));
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    const Eigen::Vector3d z = frame->axes.col(2);
    worst_long = std::max(worst_long, std::min(AngleDeg(z, Eigen::Vector3d::UnitX()), AngleDeg(-z, Eigen::Vector3d::UnitX())));
    if (z.x() > 0) ++right_pole;
    if (AngleDeg(frame->axes.col(0), -Eigen::Vector3d::UnitY()) < 10) ++right_hilum;
  }
  std::printf("[ figures ] %d synthetic patients: superior pole right %d, hilum within 10 deg %d, long axis worst "
              "%.2f deg\n", n, right_pole, right_hilum, worst_long);
  EXPECT_LT(worst_long, 3.0);
  EXPECT_EQ(right_hilum, n);
  EXPECT_GE(right_pole, n - 1);  // the wider-end rule; the generator's asymmetry can be as small as 1 %
}

TEST(CanonicalFrame, MirrorGivesALeftHandedFrame) {
  CanonicalFrameOptions o;
  o.mirror = true;
  auto frame = ComputeCanonicalFrame(Parenchyma(MakePrototypeKidney()), o);
  ASSERT_TRUE(frame.ok());
  EXPECT_TRUE(frame->mirrored);
  EXPECT_NEAR(frame->axes.determinant(), -1.0, 1e-9);
  EXPECT_THROW(frame->CanonicalFromMesh(), std::logic_error);
}

TEST(CanonicalFrame, DegenerateMeshesGiveErrors) {
  // Near-spherical: a kidney squashed to equal axes is not possible simply, so use a sphere-like icosahedron.
  TriangleMesh sphere = Parenchyma(MakePrototypeKidney());
  for (auto& p : sphere.positions) p = p.normalized() * 30.f;
  auto s = ComputeCanonicalFrame(sphere);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("spherical"), std::string::npos) << s.status().message();

  TriangleMesh tiny;
  tiny.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.faces = {{0, 1, 2}};
  auto t = ComputeCanonicalFrame(tiny);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("too few"), std::string::npos) << t.status().message();

  TriangleMesh bad = Parenchyma(MakePrototypeKidney());
  bad.positions[5].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(ComputeCanonicalFrame(bad).ok());

  EXPECT_FALSE(ComputePrincipalFrame({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}).ok());
}

// Mean concavity (mm) of the mesh vertices of the central band on the side sign * X > 0.2 * extent of the canonical
// frame: the offset of the mean of the vertices within `radius` along the outward vertex normal (> 0 concave).
double SideConcavity(const TriangleMesh& mesh, const CanonicalFrame& frame, double sign, double half, double radius) {
  std::vector<Eigen::Vector3d> p;
  for (const auto& v : mesh.positions) p.push_back(frame.ToCanonical(v.cast<double>()));
  double x_extent = 0;
  for (const auto& q : p) x_extent = std::max(x_extent, sign * q.x());
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p[i].z()) > 0.4 * half || sign * p[i].x() < 0.2 * x_extent) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int k = 0;
    for (const auto& q : p)
      if ((q - p[i]).squaredNorm() < radius * radius) mean += q, ++k;
    const Eigen::Vector3d normal = frame.axes.transpose() * mesh.normals[i].cast<double>().normalized();
    sum += (mean / k - p[i]).dot(normal);
    ++n;
  }
  return n > 0 ? sum / n : -1e9;
}

TEST(CanonicalFrame, RealKidneyLongAxisAndConcaveHilum) {
  const std::filesystem::path path = std::filesystem::path(TWINLABEL_SHARED_DATA_DIR) / "sks-kidney-models/kidney.vtk";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no real kidney mesh at " << path << " (shared data absent)";
  auto mesh = LoadMesh(path.string());
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  auto frame = ComputeCanonicalFrame(*mesh);
  ASSERT_TRUE(frame.ok()) << frame.status().message();
  // Z is the long axis: the largest extent of the mesh lies along it.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& v : mesh->positions) {
    const Eigen::Vector3d p = frame->ToCanonical(v.cast<double>());
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = hi - lo;
  EXPECT_GT(extent.z(), 1.2 * extent.x());
  EXPECT_GT(extent.z(), 1.2 * extent.y());
  EXPECT_GT(frame->variances.z(), 2.0 * frame->variances.x());
  EXPECT_GT(frame->variances.z(), 2.0 * frame->variances.y());
  // The hilum side (+X) is not less concave than the opposite side, measured on the mesh vertices. This mesh (a
  // scikit-surgery test kidney: flat base, domed top, straight borders) has no true dent, so both sides are convex.
  TriangleMesh m = *mesh;
  m.ComputeVertexNormals();
  if (m.SignedVolume() < 0)
    for (auto& n : m.normals) n = -n;
  const double half = 0.5 * extent.z(), radius = 10.0;
  const double hilum_side = SideConcavity(m, *frame, +1, half, radius);
  const double other_side = SideConcavity(m, *frame, -1, half, radius);
  std::printf("[ figures ] real kidney: extent X %.1f Y %.1f Z %.1f mm; Z in mesh frame (%.2f %.2f %.2f), X (%.2f %.2f "
              "%.2f); mean concavity at 10 mm: hilum side %+.3f mm, opposite %+.3f mm\n", extent.x(), extent.y(),
              extent.z(), frame->axes(0, 2), frame->axes(1, 2), frame->axes(2, 2), frame->axes(0, 0), frame->axes(1, 0),
              frame->axes(2, 0), hilum_side, other_side);
  EXPECT_GE(hilum_side, other_side - 0.05);
}

}  // namespace
}  // namespace twinlabel
