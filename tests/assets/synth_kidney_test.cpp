#include "assets/synth_kidney.h"

#include <gtest/gtest.h>

#include "assets/synth_geometry.h"

namespace twinlabel {
namespace {

TEST(SynthGeometry, IcosphereIsClosedAndOutward) {
  const TriangleMesh sphere = MakeIcosphere(3);
  EXPECT_EQ(sphere.NumFaces(), 20u * 64u);
  EXPECT_TRUE(sphere.IsWatertight());
  EXPECT_EQ(CountBadEdges(sphere), 0u);
  EXPECT_NEAR(sphere.SignedVolume(), 4.0 / 3.0 * M_PI, 0.05);
  EXPECT_TRUE(PointInsideMesh(sphere, Eigen::Vector3d(0.1, 0.2, -0.3)));
  EXPECT_FALSE(PointInsideMesh(sphere, Eigen::Vector3d(1.1, 0.0, 0.0)));
}

TEST(SynthGeometry, TubeIsClosedWithTheExpectedVolume) {
  const double radius = 3.0, length = 40.0;
  const TriangleMesh tube = MakeCylinderX(radius, length, 32, 10);
  EXPECT_TRUE(tube.IsWatertight());
  EXPECT_EQ(CountBadEdges(tube), 0u);
  // A 32-gon prism: area factor sin(2 pi / 32) * 32 / (2 pi).
  const double polygon = 0.5 * 32 * std::sin(2 * M_PI / 32) * radius * radius;
  EXPECT_NEAR(tube.SignedVolume(), polygon * length, 1e-3 * polygon * length);
  // A curved tube keeps its radius along the spline.
  const std::vector<Eigen::Vector3d> line =
      SampleSpline({{0, 0, 0}, {20, 10, 0}, {40, 0, 10}, {60, -10, 0}}, 1.0);
  for (size_t i = 1; i < line.size(); ++i) EXPECT_NEAR((line[i] - line[i - 1]).norm(), 1.0, 0.1);
  const TriangleMesh curved = MakeTube(line, [](double s) { return 2.0 + s; }, 16);
  EXPECT_TRUE(curved.IsWatertight());
  EXPECT_GT(curved.SignedVolume(), 0.0);
}

TEST(SynthKidney, TwinIsWatertightOutwardAndKidneySized) {
  const SynthKidney kidney = MakeSynthKidney({});
  const PatientTwin& twin = kidney.twin;
  ASSERT_TRUE(twin.Validate().ok()) << twin.Validate().message();
  ASSERT_EQ(twin.structures.size(), 6u);
  for (const auto& s : twin.structures) {
    SCOPED_TRACE(s.name);
    EXPECT_TRUE(s.mesh.IsWatertight());
    EXPECT_EQ(CountBadEdges(s.mesh), 0u);
    EXPECT_GT(s.mesh.SignedVolume(), 0.0);
    EXPECT_EQ(s.mesh.normals.size(), s.mesh.positions.size());
  }
  EXPECT_GE(twin.NumFaces(), 20000u);
  EXPECT_LE(twin.NumFaces(), 60000u);
  const int p = twin.FindRole(StructureRole::kParenchyma);
  ASSERT_EQ(p, 0);
  const TriangleMesh& parenchyma = twin.structures[p].mesh;
  const Eigen::Vector3d size = parenchyma.Bounds().Size();
  EXPECT_NEAR(size.x(), 110.0, 20.0);
  EXPECT_NEAR(size.y(), 60.0, 14.0);
  EXPECT_NEAR(size.z(), 30.0, 8.0);
  EXPECT_LT(parenchyma.Centroid().norm(), 1e-3);
  // Concave medial border: the hilum lies medially inside the parenchyma's bounding box, well inside the
  // medial extreme of the poles.
  EXPECT_GT(kidney.anatomy.hilum_point.y(), parenchyma.Bounds().min.y() + 5.0);
  EXPECT_TRUE(kidney.anatomy.has_tumours);
  // Exophytic: centre outside or near the surface, with part of the sphere inside. Endophytic: fully inside.
  const Eigen::Vector3d exo = kidney.anatomy.exophytic_centre;
  EXPECT_LT(MinVertexDistance(parenchyma, exo), kidney.anatomy.exophytic_radius);
  EXPECT_FALSE(PointInsideMesh(parenchyma, exo));
  const int endo = twin.FindName("tumour_endophytic");
  ASSERT_GE(endo, 0);
  for (const auto& v : twin.structures[endo].mesh.positions)
    ASSERT_TRUE(PointInsideMesh(parenchyma, v.cast<double>()));
  // The vessels start inside the parenchyma (at the hilum) and leave it.
  for (const char* name : {"artery", "vein", "ureter"}) {
    const int i = twin.FindName(name);
    ASSERT_GE(i, 0) << name;
    const TriangleMesh& tube = twin.structures[i].mesh;
    EXPECT_TRUE(PointInsideMesh(parenchyma, tube.positions[tube.positions.size() - 2].cast<double>())) << name;
    EXPECT_FALSE(PointInsideMesh(parenchyma, tube.positions.back().cast<double>())) << name;
  }
}

TEST(SynthKidney, SeedsGiveDifferentAnatomyAndTheSameSeedTheSame) {
  SynthKidneyOptions a, b;
  a.seed = 1;
  b.seed = 2;
  const SynthKidney k1 = MakeSynthKidney(a), k1_again = MakeSynthKidney(a), k2 = MakeSynthKidney(b);
  EXPECT_EQ(k1.twin.structures[0].mesh.positions, k1_again.twin.structures[0].mesh.positions);
  const Eigen::Vector3d s1 = k1.twin.structures[0].mesh.Bounds().Size();
  const Eigen::Vector3d s2 = k2.twin.structures[0].mesh.Bounds().Size();
  EXPECT_GT((s1 - s2).norm(), 1.0);
  EXPECT_GT((k1.anatomy.exophytic_centre - k2.anatomy.exophytic_centre).norm(), 3.0);
  const int v1 = k1.twin.FindName("vein"), v2 = k2.twin.FindName("vein");
  EXPECT_GT((k1.twin.structures[v1].mesh.positions.back() - k2.twin.structures[v2].mesh.positions.back()).norm(), 2.0f);
}

TEST(SynthKidney, PrototypeHasNoTumour) {
  const PatientTwin proto = MakePrototypeKidney();
  EXPECT_EQ(proto.FindRole(StructureRole::kTumour), -1);
  ASSERT_EQ(proto.FindRole(StructureRole::kParenchyma), 0);
  EXPECT_TRUE(proto.structures[0].mesh.IsWatertight());
  const Eigen::Vector3d size = proto.structures[0].mesh.Bounds().Size();
  EXPECT_NEAR(size.x(), 110.0, 3.0);
  EXPECT_NEAR(size.y(), 60.0, 6.0);
  EXPECT_NEAR(size.z(), 30.0, 3.0);
}

}  // namespace
}  // namespace twinlabel
