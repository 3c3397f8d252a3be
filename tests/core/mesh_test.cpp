#include "core/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

TEST(MeshTest, BoxAreaVolumeCentroidBounds) {
  TriangleMesh box = MakeBox(Eigen::Vector3d(2, 3, 4));
  for (auto& p : box.positions) p += Eigen::Vector3f(10, -5, 7);
  ASSERT_TRUE(box.Validate().ok()) << box.Validate().message();
  EXPECT_TRUE(box.IsWatertight());
  EXPECT_NEAR(box.SurfaceArea(), 2 * (2 * 3 + 3 * 4 + 2 * 4), 1e-9);
  EXPECT_NEAR(box.SignedVolume(), 24.0, 1e-9);
  const Eigen::Vector3d c = box.Centroid();
  EXPECT_NEAR((c - Eigen::Vector3d(10, -5, 7)).norm(), 0.0, 1e-6);
  const BoundingBox b = box.Bounds();
  EXPECT_NEAR((b.min - Eigen::Vector3d(9, -6.5, 5)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((b.max - Eigen::Vector3d(11, -3.5, 9)).norm(), 0.0, 1e-6);
}

TEST(MeshTest, FlippedBoxHasNegativeVolume) {
  TriangleMesh box = MakeBox(Eigen::Vector3d(1, 1, 1));
  for (auto& f : box.faces) std::swap(f[1], f[2]);
  EXPECT_NEAR(box.SignedVolume(), -1.0, 1e-9);
  // The volume-weighted centroid does not depend on orientation.
  EXPECT_LT(box.Centroid().norm(), 1e-6);
}

// Closed and outward (what back-face culling needs): the primitives are; flipped, opened, or with one face turned
// (watertight still, but wound inconsistently) they are not.
TEST(MeshTest, ClosedOutwardNeedsEveryEdgeWoundBothWaysAndPositiveVolume) {
  const TriangleMesh box = MakeBox(Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(box.IsClosedOutward());
  EXPECT_TRUE(MakeUvSphere(5, 16, 8).IsClosedOutward());
  TriangleMesh flipped = box;
  for (auto& f : flipped.faces) std::swap(f[1], f[2]);
  EXPECT_TRUE(flipped.IsWatertight());
  EXPECT_FALSE(flipped.IsClosedOutward());  // consistent, but inward
  TriangleMesh open = box;
  open.faces.pop_back();
  EXPECT_FALSE(open.IsClosedOutward());
  TriangleMesh one_turned = box;
  std::swap(one_turned.faces[0][1], one_turned.faces[0][2]);
  EXPECT_TRUE(one_turned.IsWatertight());
  EXPECT_FALSE(one_turned.IsClosedOutward());
  EXPECT_FALSE(TriangleMesh().IsClosedOutward());
}

TEST(MeshTest, UvSphereMatchesAnalyticAreaAndVolume) {
  const double r = 25.0;
  const TriangleMesh sphere = MakeUvSphere(r, 256, 128);
  ASSERT_TRUE(sphere.Validate().ok());
  EXPECT_TRUE(sphere.IsWatertight());
  EXPECT_EQ(sphere.NumFaces(), 2u * 256 * 127);
  // An inscribed polyhedron underestimates both, by O(1/n^2).
  const double area = 4 * M_PI * r * r, volume = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_LT(sphere.SurfaceArea(), area);
  EXPECT_GT(sphere.SurfaceArea(), area * (1 - 1e-3));
  EXPECT_LT(sphere.SignedVolume(), volume);
  EXPECT_GT(sphere.SignedVolume(), volume * (1 - 1e-3));
  EXPECT_LT(sphere.Centroid().norm(), 1e-3);
}

TEST(MeshTest, EllipsoidIsClosedOutwardAndNearAnalyticVolume) {
  const Eigen::Vector3d radii(30, 20, 15);
  const TriangleMesh e = MakeEllipsoid(radii, 20);
  ASSERT_TRUE(e.Validate().ok());
  EXPECT_EQ(e.NumFaces(), 20u * 20 * 20);
  EXPECT_EQ(e.NumVertices(), 10u * 20 * 20 + 2);  // Euler: V = F / 2 + 2
  EXPECT_TRUE(e.IsWatertight());
  const double volume = 4.0 / 3.0 * M_PI * radii.prod();
  EXPECT_NEAR(e.SignedVolume(), volume, 5e-3 * volume);
  const BoundingBox b = e.Bounds();
  EXPECT_NEAR(b.max.x(), 30, 0.05);
  EXPECT_NEAR(b.min.y(), -20, 0.1);
}

TEST(MeshTest, OpenMeshIsNotWatertightAndUsesSurfaceCentroid) {
  TriangleMesh box = MakeBox(Eigen::Vector3d(2, 2, 2));
  box.faces.pop_back();
  box.faces.pop_back();  // remove the +x face
  EXPECT_FALSE(box.IsWatertight());
  // Area-weighted surface centroid of five unit-area-4 faces: x = (-1 * 4 + 0 * 16) / 20.
  const Eigen::Vector3d c = box.Centroid();
  EXPECT_NEAR(c.x(), -0.2, 1e-6);
  EXPECT_NEAR(c.y(), 0.0, 1e-6);
  TriangleMesh empty;
  EXPECT_FALSE(empty.IsWatertight());
}

TEST(MeshTest, EdgeUsedThreeTimesIsNotWatertight) {
  TriangleMesh box = MakeBox(Eigen::Vector3d(1, 1, 1));
  box.positions.emplace_back(5.f, 5.f, 5.f);
  box.faces.push_back({box.faces[0][0], box.faces[0][1], 8});
  EXPECT_FALSE(box.IsWatertight());
}

TEST(MeshTest, ValidateRejectsBadInput) {
  TriangleMesh mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  ASSERT_TRUE(mesh.Validate().ok());

  TriangleMesh nan = mesh;
  nan.positions[3].y() = std::numeric_limits<float>::quiet_NaN();
  Status s = nan.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("vertex 3"), std::string::npos) << s.message();

  TriangleMesh inf = mesh;
  inf.positions[0].x() = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(inf.Validate().ok());

  TriangleMesh bad_index = mesh;
  bad_index.faces[5][2] = 8;
  s = bad_index.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("face 5"), std::string::npos) << s.message();

  TriangleMesh no_faces = mesh;
  no_faces.faces.clear();
  s = no_faces.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no faces"), std::string::npos) << s.message();
  EXPECT_TRUE(no_faces.Validate(/*require_faces=*/false).ok());

  TriangleMesh bad_normals = mesh;
  bad_normals.normals.resize(3);
  s = bad_normals.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("normals"), std::string::npos) << s.message();

  TriangleMesh nan_uv = mesh;
  nan_uv.uvs.assign(8, Eigen::Vector2f(0.5f, 0.5f));
  ASSERT_TRUE(nan_uv.Validate().ok());
  nan_uv.uvs[2].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(nan_uv.Validate().ok());

  TriangleMesh bad_colors = mesh;
  bad_colors.colors.resize(9);
  EXPECT_FALSE(bad_colors.Validate().ok());
}

TEST(MeshTest, VertexNormalsPointOutward) {
  TriangleMesh sphere = MakeUvSphere(10, 32, 16);
  sphere.ComputeVertexNormals();
  ASSERT_EQ(sphere.normals.size(), sphere.positions.size());
  for (size_t i = 0; i < sphere.positions.size(); ++i) {
    const Eigen::Vector3f radial = sphere.positions[i].normalized();
    EXPECT_NEAR(sphere.normals[i].norm(), 1.0f, 1e-5f);
    EXPECT_GT(sphere.normals[i].dot(radial), 0.99f) << "vertex " << i;
  }
}

TEST(MeshTest, SamplePointsDeterministicOnSurfaceAndAreaWeighted) {
  // Two disjoint squares in z = 0 and z = 10, the second with 3x the area.
  TriangleMesh mesh;
  auto add_square = [&](float size, float z) {
    TriangleMesh q;
    q.positions = {{0, 0, z}, {size, 0, z}, {size, size, z}, {0, size, z}};
    q.faces = {{0, 1, 2}, {0, 2, 3}};
    mesh.Append(q);
  };
  add_square(1.0f, 0.0f);
  add_square(std::sqrt(3.0f), 10.0f);
  std::vector<Eigen::Vector3d> normals;
  const auto a = mesh.SamplePoints(20000, 42, &normals);
  const auto b = mesh.SamplePoints(20000, 42);
  const auto c = mesh.SamplePoints(20000, 43);
  ASSERT_EQ(a.size(), 20000u);
  ASSERT_EQ(normals.size(), 20000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  size_t upper = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool top = a[i].z() > 5;
    upper += top;
    const double size = top ? std::sqrt(3.0) : 1.0;
    EXPECT_GE(a[i].x(), -1e-9);
    EXPECT_LE(a[i].x(), size + 1e-6);
    EXPECT_GE(a[i].y(), -1e-9);
    EXPECT_LE(a[i].y(), size + 1e-6);
    EXPECT_NEAR(normals[i].z(), 1.0, 1e-9);
  }
  // Expected 15000 of 20000 with standard deviation ~61.
  EXPECT_NEAR(static_cast<double>(upper), 15000.0, 300.0);
  // Uniform within a square: the mean of x over the lower square is size / 2.
  double sum_x = 0;
  size_t lower = 0;
  for (const auto& p : a)
    if (p.z() < 5) sum_x += p.x(), ++lower;
  EXPECT_NEAR(sum_x / lower, 0.5, 0.02);
  TriangleMesh empty;
  EXPECT_TRUE(empty.SamplePoints(10, 1).empty());
}

TEST(MeshTest, ScaleAndAppend) {
  TriangleMesh box = MakeBox(Eigen::Vector3d(1, 1, 1));
  box.ComputeVertexNormals();
  TriangleMesh scaled = box;
  scaled.Scale(10.0);
  EXPECT_NEAR(scaled.SignedVolume(), 1000.0, 1e-6);
  EXPECT_EQ(scaled.normals, box.normals);
  EXPECT_THROW(scaled.Scale(0.0), std::invalid_argument);

  TriangleMesh joined = box;  // has normals
  TriangleMesh other = MakeBox(Eigen::Vector3d(2, 2, 2));  // no normals
  for (auto& p : other.positions) p += Eigen::Vector3f(5, 0, 0);
  joined.Append(other);
  EXPECT_EQ(joined.NumVertices(), 16u);
  EXPECT_EQ(joined.NumFaces(), 24u);
  EXPECT_TRUE(joined.normals.empty());
  ASSERT_TRUE(joined.Validate().ok());
  EXPECT_NEAR(joined.SignedVolume(), 9.0, 1e-6);
  EXPECT_TRUE(joined.IsWatertight());

  TriangleMesh from_empty;
  from_empty.Append(box);
  EXPECT_EQ(from_empty.normals.size(), 8u);
  EXPECT_EQ(from_empty.faces, box.faces);
}

TEST(MeshTest, BoundingBoxEmpty) {
  BoundingBox b;
  EXPECT_TRUE(b.Empty());
  EXPECT_EQ(b.Diagonal(), 0.0);
  TriangleMesh mesh;
  EXPECT_TRUE(mesh.Bounds().Empty());
}

}  // namespace
}  // namespace twinlabel
