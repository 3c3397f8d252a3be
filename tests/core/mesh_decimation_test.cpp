#include "core/mesh_decimation.h"

#include <gtest/gtest.h>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

// Distance of p from the ellipsoid surface with these radii, measured along the radial direction (mm).
double RadialError(const Eigen::Vector3d& p, const Eigen::Vector3d& radii) {
  const double s = p.cwiseQuotient(radii).norm();
  return std::abs(1.0 - 1.0 / s) * p.norm();
}

TEST(MeshDecimationTest, CoarseEllipsoidKeepsItsShapeUnderTheFaceBudget) {
  const Eigen::Vector3d radii(35, 55, 28);
  const TriangleMesh fine = MakeEllipsoid(radii, 60);
  ASSERT_GT(fine.faces.size(), 50000u);
  MeshDecimationOptions options;
  options.target_faces = 4000;
  const MeshDecimationResult coarse = DecimateByClustering(fine, options);
  EXPECT_LE(coarse.mesh.faces.size(), options.target_faces);
  EXPECT_GE(coarse.mesh.faces.size(), options.target_faces / 2);
  EXPECT_EQ(coarse.mesh.normals.size(), coarse.mesh.positions.size());
  ASSERT_GT(coarse.cell_mm, 0.0);
  EXPECT_LT(coarse.cell_mm, 10.0);
  ASSERT_TRUE(coarse.mesh.Validate().ok());
  // Every coarse vertex is a mean of fine surface vertices in one cell: within a cell of the surface.
  double worst = 0;
  for (const auto& p : coarse.mesh.positions) worst = std::max(worst, RadialError(p.cast<double>(), radii));
  EXPECT_LT(worst, coarse.cell_mm);
  // Same extent to within a cell, similar area and enclosed volume, normals still outward.
  const BoundingBox a = fine.Bounds(), b = coarse.mesh.Bounds();
  EXPECT_LT((a.min - b.min).cwiseAbs().maxCoeff(), coarse.cell_mm);
  EXPECT_LT((a.max - b.max).cwiseAbs().maxCoeff(), coarse.cell_mm);
  EXPECT_NEAR(coarse.mesh.SignedVolume() / fine.SignedVolume(), 1.0, 0.05);
  EXPECT_NEAR(coarse.mesh.SurfaceArea() / fine.SurfaceArea(), 1.0, 0.08);
  int outward = 0;
  for (size_t v = 0; v < coarse.mesh.positions.size(); ++v)
    outward += coarse.mesh.normals[v].dot(coarse.mesh.positions[v]) > 0;
  EXPECT_GT(outward, static_cast<int>(0.98 * coarse.mesh.positions.size()));
}

TEST(MeshDecimationTest, SmallMeshIsKeptAsItIs) {
  const TriangleMesh mesh = MakeEllipsoid(Eigen::Vector3d(10, 10, 10), 4);
  MeshDecimationOptions options;
  options.target_faces = mesh.faces.size();
  const MeshDecimationResult same = DecimateByClustering(mesh, options);
  EXPECT_EQ(same.mesh.faces, mesh.faces);
  EXPECT_EQ(same.mesh.positions, mesh.positions);
  EXPECT_EQ(same.rounds, 0);
  options.target_faces = 2;
  EXPECT_THROW(DecimateByClustering(mesh, options), std::invalid_argument);
}

}  // namespace
}  // namespace twinlabel
