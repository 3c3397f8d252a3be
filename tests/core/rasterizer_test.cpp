#include "core/rasterizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

CameraModel MakeCamera(int width, int height, double f, double cx, double cy) {
  CameraModel cam;
  cam.width = width;
  cam.height = height;
  cam.fx = f;
  cam.fy = f * 1.03;
  cam.cx = cx;
  cam.cy = cy;
  return cam;
}

PatientTwin SingleStructureTwin(TriangleMesh mesh, const std::string& name = "part") {
  PatientTwin twin;
  TwinStructure s;
  s.name = name;
  s.mesh = std::move(mesh);
  twin.structures.push_back(std::move(s));
  return twin;
}

Rigid3 RandomPose(std::mt19937& gen, double z) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(u(gen), u(gen), u(gen)).normalized();
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * u(gen), axis)),
                Eigen::Vector3d(10 * u(gen), 10 * u(gen), z + 10 * u(gen)));
}

// Reference classification of a pixel centre against a screen triangle: +1 strictly inside, -1 strictly
// outside, 0 within tol of an edge (a tie, either answer is right).
int ClassifyPixel(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double x, double y,
                  double tol) {
  auto edge = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    return ((q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x())) / (q - p).norm();
  };
  double e[3] = {edge(a, b), edge(b, c), edge(c, a)};
  const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  if (area < 0)
    for (double& v : e) v = -v;
  if (e[0] > tol && e[1] > tol && e[2] > tol) return 1;
  if (e[0] < -tol || e[1] < -tol || e[2] < -tol) return -1;
  return 0;
}

TEST(RasterizerTest, SingleTriangleCoverageIsExactlyThePixelCentresInside) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-30, 30);
  const CameraModel cam = MakeCamera(96, 80, 110.0, 47.3, 39.1);
  size_t total_inside = 0, total_ties = 0;
  for (int trial = 0; trial < 200; ++trial) {
    TriangleMesh tri;
    for (int k = 0; k < 3; ++k) tri.positions.emplace_back(u(gen), u(gen), 0.5 * u(gen));
    tri.faces = {{0, 1, 2}};
    const PatientTwin twin = SingleStructureTwin(tri);
    const Rigid3 pose = RandomPose(gen, 120);
    const RasterImage image = Rasterize(cam, pose, twin);
    Eigen::Vector2d px[3];
    bool in_front = true;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = pose * tri.positions[k].cast<double>();
      in_front &= p.z() > 1.0;
      px[k] = cam.ProjectPinhole(p);
    }
    ASSERT_TRUE(in_front);
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const int ref = ClassifyPixel(px[0], px[1], px[2], x, y, 1e-9);
        if (ref == 0) {
          ++total_ties;
          continue;
        }
        total_inside += ref > 0;
        ASSERT_EQ(image.Covered(x, y), ref > 0) << "trial " << trial << " pixel " << x << "," << y;
        if (ref > 0) {
          ASSERT_EQ(image.face_id[y * cam.width + x], 0);
        }
      }
    }
    EXPECT_EQ(image.stats.pixels_written, image.CountPixels());
  }
  EXPECT_GT(total_inside, 20000u);
  EXPECT_LT(total_ties, 10u);
}

TEST(RasterizerTest, PlanarGridWithEdgesThroughPixelCentresIsDrawnOnce) {
  // fx = fy = 100 at z = 100 mm: 1 mm = 1 px, and every grid vertex lands on a pixel centre, so many pixel
  // centres lie exactly on shared edges and on vertices shared by six triangles.
  CameraModel cam;
  cam.width = 48;
  cam.height = 40;
  cam.fx = cam.fy = 100;
  cam.cx = 0;
  cam.cy = 0;
  TriangleMesh grid;
  const int x0 = 10, y0 = 5, nx = 5, ny = 4, step = 4;  // covers x in [10, 30], y in [5, 21]
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) grid.positions.emplace_back(x0 + i * step, y0 + j * step, 100.f);
  auto id = [&](int i, int j) { return static_cast<uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      // Alternate the diagonal so both diagonal directions appear.
      if ((i + j) % 2 == 0) {
        grid.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        grid.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        grid.faces.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        grid.faces.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  const PatientTwin twin = SingleStructureTwin(grid);
  for (bool flip : {false, true}) {
    PatientTwin t = twin;
    if (flip)
      for (auto& f : t.structures[0].mesh.faces) std::swap(f[1], f[2]);
    const RasterImage image = Rasterize(cam, Rigid3::Identity(), t);
    // Top-left rule on the outer boundary: left column and top row in, right column and bottom row out.
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const bool expected = x >= x0 && x < x0 + nx * step && y >= y0 && y < y0 + ny * step;
        ASSERT_EQ(image.Covered(x, y), expected) << x << "," << y << " flip " << flip;
      }
    }
    EXPECT_EQ(image.CountPixels(), static_cast<size_t>(nx * step * ny * step));
    // No pixel written twice: shared edges and shared vertices belong to exactly one triangle.
    EXPECT_EQ(image.stats.pixels_written, image.CountPixels());
    for (size_t i = 0; i < image.depth.size(); ++i)
      if (image.structure_id[i] >= 0) {
        ASSERT_NEAR(image.depth[i], 100.0f, 1e-4f);
      }
  }
}

// Convex hull (counter-clockwise, monotone chain) of 2D points.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// Signed distance (px) of a point to a counter-clockwise convex polygon: positive inside.
double HullDistance(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  double d = 1e300;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    const Eigen::Vector2d e = b - a;
    d = std::min(d, (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / e.norm());
  }
  return d;
}

TEST(RasterizerTest, ConvexClosedMeshCoversExactlyTheHullOfProjectedVertices) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 12));
  const CameraModel cam = MakeCamera(160, 128, 180.0, 80.2, 63.7);
  std::mt19937 gen(11);
  for (int trial = 0; trial < 6; ++trial) {
    const Rigid3 pose = RandomPose(gen, 200);
    std::vector<Eigen::Vector2d> projected;
    for (const auto& p : twin.structures[0].mesh.positions) projected.push_back(cam.ProjectPinhole(pose * p.cast<double>()));
    const std::vector<Eigen::Vector2d> hull = ConvexHull(projected);
    RasterOptions culled;
    culled.cull_backfaces = true;
    const RasterImage both = Rasterize(cam, pose, twin);
    const RasterImage front = Rasterize(cam, pose, twin, culled);
    size_t checked = 0;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const double d = HullDistance(hull, Eigen::Vector2d(x, y));
        if (std::abs(d) < 1e-7) continue;
        ++checked;
        ASSERT_EQ(both.Covered(x, y), d > 0) << "trial " << trial << " at " << x << "," << y;
        ASSERT_EQ(front.Covered(x, y), d > 0) << "trial " << trial << " at " << x << "," << y;
      }
    }
    EXPECT_GT(checked, static_cast<size_t>(cam.width * cam.height - 10));
    EXPECT_GT(both.CountPixels(), 1000u);
    // Front faces of a convex surface do not overlap: every covered pixel is written exactly once.
    EXPECT_EQ(front.stats.pixels_written, front.CountPixels());
    EXPECT_GT(front.stats.faces_culled, front.stats.faces / 3);
    // Without culling the back faces are drawn too but lose the depth test (or come first and are overwritten).
    EXPECT_GT(both.stats.pixels_written, both.CountPixels());
    for (size_t i = 0; i < both.depth.size(); ++i) {
      if (both.structure_id[i] < 0) continue;
      ASSERT_EQ(both.face_id[i], front.face_id[i]);
      ASSERT_NEAR(both.depth[i], front.depth[i], 1e-4f);
    }
  }
}

TEST(RasterizerTest, DepthBufferKeepsTheNearerStructure) {
  PatientTwin twin;
  for (int k = 0; k < 2; ++k) {
    TwinStructure s;
    s.name = k == 0 ? "far" : "near";
    s.mesh = MakeBox(Eigen::Vector3d(40, 40, 10));
    // Structure 0 at z = 200 (front face at 195), structure 1 at z = 150 shifted right (front face at 145).
    const Eigen::Vector3f offset = k == 0 ? Eigen::Vector3f(0, 0, 200) : Eigen::Vector3f(20, 0, 150);
    for (auto& p : s.mesh.positions) p += offset;
    twin.structures.push_back(s);
  }
  const CameraModel cam = MakeCamera(200, 160, 300.0, 99.5, 79.5);
  const RasterImage image = Rasterize(cam, Rigid3::Identity(), twin);
  ASSERT_TRUE(image.CountPixels(0) > 1000 && image.CountPixels(1) > 1000);
  size_t overlap = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = static_cast<size_t>(y) * cam.width + x;
      const Eigen::Vector3d ray = cam.UnprojectRay(Eigen::Vector2d(x, y));
      // Pixel centres seeing the near box's front face (x in [0, 40] at z = 145), away from its border.
      const Eigen::Vector3d on_near = ray * 145.0;
      const bool near_hit = on_near.x() > 0.5 && on_near.x() < 39.5 && std::abs(on_near.y()) < 19.5;
      const Eigen::Vector3d on_far = ray * 195.0;
      const bool far_hit = std::abs(on_far.x()) < 19.5 && std::abs(on_far.y()) < 19.5;
      if (near_hit) {
        ASSERT_EQ(image.structure_id[i], 1) << x << "," << y;
        ASSERT_NEAR(image.depth[i], 145.0f, 1e-3f);
        overlap += far_hit;
      } else if (far_hit && on_near.x() < -0.5) {
        ASSERT_EQ(image.structure_id[i], 0) << x << "," << y;
        ASSERT_NEAR(image.depth[i], 195.0f, 1e-3f);
      }
    }
  }
  EXPECT_GT(overlap, 500u);
  // Swapping the order of the structures changes ids but not which surface wins.
  PatientTwin swapped = twin;
  std::swap(swapped.structures[0], swapped.structures[1]);
  const RasterImage image2 = Rasterize(cam, Rigid3::Identity(), swapped);
  for (size_t i = 0; i < image.depth.size(); ++i) {
    if (image.structure_id[i] < 0) {
      ASSERT_LT(image2.structure_id[i], 0);
      continue;
    }
    ASSERT_EQ(image2.structure_id[i], 1 - image.structure_id[i]);
  }
  // Identical surfaces: the lower structure index wins the tie.
  PatientTwin twins;
  twins.structures = {twin.structures[0], twin.structures[0]};
  const RasterImage tie = Rasterize(cam, Rigid3::Identity(), twins);
  EXPECT_GT(tie.CountPixels(0), 1000u);
  EXPECT_EQ(tie.CountPixels(1), 0u);
  // Only the listed structure is drawn.
  RasterOptions only_far;
  only_far.structures = {0};
  EXPECT_EQ(Rasterize(cam, Rigid3::Identity(), twin, only_far).CountPixels(1), 0u);
}

TEST(RasterizerTest, LiftPixelReprojectsToThePixelCentre) {
  PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(45, 30, 22), 10), "kidney");
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.mesh = MakeUvSphere(9, 24, 12);
  for (auto& p : tumour.mesh.positions) p += Eigen::Vector3f(30, 10, 12);
  twin.structures.push_back(tumour);
  const CameraModel cam = MakeCamera(320, 256, 350.0, 160.4, 127.8);
  std::mt19937 gen(5);
  for (int trial = 0; trial < 4; ++trial) {
    const Rigid3 pose = RandomPose(gen, 180);
    const RasterImage image = Rasterize(cam, pose, twin);
    ASSERT_GT(image.CountPixels(), 5000u);
    double worst_px = 0, worst_depth = 0;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const auto p = LiftPixel(image, twin, x, y);
        const size_t i = static_cast<size_t>(y) * cam.width + x;
        ASSERT_EQ(p.has_value(), image.structure_id[i] >= 0);
        if (!p) {
          ASSERT_TRUE(std::isinf(image.depth[i]));
          continue;
        }
        const Eigen::Vector3d p_in_cam = pose * *p;
        worst_px = std::max(worst_px, (cam.ProjectPinhole(p_in_cam) - Eigen::Vector2d(x, y)).norm());
        worst_depth = std::max(worst_depth, std::abs(p_in_cam.z() - image.depth[i]));
        const Eigen::Vector2f b = image.bary[i];
        ASSERT_GE(b.x(), -1e-4f);
        ASSERT_GE(b.y(), -1e-4f);
        ASSERT_LE(b.x() + b.y(), 1.0f + 1e-4f);
      }
    }
    EXPECT_LT(worst_px, 1e-3);
    EXPECT_LT(worst_depth, 1e-3);
  }
  EXPECT_FALSE(LiftPixel(Rasterize(cam, Rigid3::Identity(), twin), twin, -1, 0).has_value());
}

TEST(RasterizerTest, NothingDrawnBehindTheCameraOrOffScreen) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 8));
  const CameraModel cam = MakeCamera(128, 96, 150.0, 64, 48);
  // In front, on the optical axis: sanity.
  EXPECT_GT(Rasterize(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 150)), twin).CountPixels(),
            1000u);
  // Behind the camera: a pinhole without near handling would draw it mirrored.
  const RasterImage behind = Rasterize(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -150)), twin);
  EXPECT_EQ(behind.CountPixels(), 0u);
  EXPECT_EQ(behind.stats.faces_behind, twin.NumFaces());
  EXPECT_TRUE(std::all_of(behind.depth.begin(), behind.depth.end(), [](float d) { return std::isinf(d); }));
  // Beside the camera, out of the field of view.
  EXPECT_EQ(Rasterize(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(500, 0, 100)), twin).CountPixels(),
            0u);
  EXPECT_EQ(RenderDepth(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -150)), twin).size(),
            static_cast<size_t>(cam.width * cam.height));
}

TEST(RasterizerTest, TrianglesCrossingTheNearPlaneAreClipped) {
  // A long quad in the plane y = 20 from z = -300 (behind) to z = +300: only the part beyond the near plane
  // may appear, and it must appear exactly where the pixel rays meet it.
  TriangleMesh quad;
  quad.positions = {{-50, 20, -300}, {50, 20, -300}, {50, 20, 300}, {-50, 20, 300}};
  quad.faces = {{0, 1, 2}, {0, 2, 3}};
  const PatientTwin twin = SingleStructureTwin(quad);
  const CameraModel cam = MakeCamera(120, 100, 80.0, 59.5, 49.5);
  RasterOptions options;
  options.near_mm = 5.0;
  const RasterImage image = Rasterize(cam, Rigid3::Identity(), twin, options);
  EXPECT_EQ(image.stats.faces_clipped, 2u);
  size_t hits = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d ray = cam.UnprojectRay(Eigen::Vector2d(x, y));
      int expected = -1;  // -1 miss, 1 hit, 0 too close to a boundary to tell
      if (ray.y() > 1e-9) {
        const double z = 20.0 / ray.y();
        const double px = ray.x() * z;
        if (z > 5.0 + 1e-6 && z < 300 - 1e-6 && std::abs(px) < 50 - 1e-6) expected = 1;
        if (std::abs(z - 5.0) < 1e-6 || std::abs(z - 300) < 1e-6 || std::abs(std::abs(px) - 50) < 1e-6) expected = 0;
      }
      if (expected == 0) continue;
      ASSERT_EQ(image.Covered(x, y), expected == 1) << x << "," << y;
      if (expected == 1) {
        ++hits;
        ASSERT_NEAR(image.depth[y * cam.width + x], 20.0 / ray.y(), 1e-3 * 20.0 / ray.y());
      }
    }
  }
  EXPECT_GT(hits, 2000u);
  EXPECT_LT(hits, static_cast<size_t>(cam.width * cam.height / 2));
}

TEST(RasterizerTest, CameraInsideAClosedBoxSeesItEverywhere) {
  const PatientTwin twin = SingleStructureTwin(MakeBox(Eigen::Vector3d(100, 100, 100)));
  const CameraModel cam = MakeCamera(64, 48, 30.0, 31.5, 23.5);  // wide field of view
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                    Eigen::Vector3d(5, -3, 10));
  const RasterImage image = Rasterize(cam, pose, twin);
  EXPECT_EQ(image.CountPixels(), static_cast<size_t>(cam.width * cam.height));
  EXPECT_GT(image.stats.faces_clipped, 0u);
  const Rigid3 twin_from_cam = pose.Inverse();
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const auto p = LiftPixel(image, twin, x, y);
      ASSERT_TRUE(p.has_value());
      // The lifted point lies on the box surface (max-norm 50) and on the ray of the pixel.
      ASSERT_NEAR(p->cwiseAbs().maxCoeff(), 50.0, 1e-3);
      const Eigen::Vector3d ray = cam.UnprojectRay(Eigen::Vector2d(x, y));
      const Eigen::Vector3d expected = twin_from_cam * (ray * image.depth[y * cam.width + x]);
      ASSERT_NEAR((expected - *p).norm(), 0.0, 1e-3);
    }
  }
}

TEST(RasterizerTest, BackFaceCullingDropsFacesSeenFromBehind) {
  TriangleMesh tri;
  tri.positions = {{-10, -10, 0}, {10, -10, 0}, {0, 10, 0}};
  tri.faces = {{0, 1, 2}};  // normal +z: faces away from a camera at z < 0 looking along +z
  const PatientTwin twin = SingleStructureTwin(tri);
  const CameraModel cam = MakeCamera(64, 64, 100.0, 31.5, 31.5);
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 100));
  RasterOptions cull;
  cull.cull_backfaces = true;
  EXPECT_GT(Rasterize(cam, pose, twin).CountPixels(), 100u);
  EXPECT_EQ(Rasterize(cam, pose, twin, cull).CountPixels(), 0u);
  // Turned around (180 degrees about y), it faces the camera.
  const Rigid3 turned(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())), pose.translation);
  EXPECT_GT(Rasterize(cam, turned, twin, cull).CountPixels(), 100u);
}

TEST(RasterizerTest, LambertShadingAndColours) {
  PatientTwin twin = SingleStructureTwin(MakeUvSphere(20, 64, 32));
  twin.structures[0].color = Eigen::Vector3f(1.0f, 0.5f, 0.25f);
  const CameraModel cam = MakeCamera(128, 128, 200.0, 63.5, 63.5);
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 150));
  RasterOptions options;
  options.want_color = true;
  options.ambient = 0.2f;
  const RasterImage image = Rasterize(cam, pose, twin, options);
  ASSERT_EQ(image.color_rgb.size(), static_cast<size_t>(3 * 128 * 128));
  const size_t centre = static_cast<size_t>(64) * 128 + 64;
  // Facing the headlight: full colour.
  EXPECT_NEAR(image.color_rgb[3 * centre], 255, 3);
  EXPECT_NEAR(image.color_rgb[3 * centre + 1], 128, 3);
  EXPECT_NEAR(image.color_rgb[3 * centre + 2], 64, 3);
  // Near the silhouette the surface is seen at a grazing angle: darker, but not below the ambient share.
  int rim_x = 64;
  while (rim_x + 1 < 128 && image.Covered(rim_x + 1, 64)) ++rim_x;
  const uint8_t rim_red = image.color_rgb[3 * (static_cast<size_t>(64) * 128 + rim_x)];
  EXPECT_LT(rim_red, 200);
  EXPECT_GE(rim_red, 50);
  EXPECT_EQ(image.color_rgb[0], 0);  // background

  // A texture on uvs overrides the structure colour.
  TriangleMesh& mesh = twin.structures[0].mesh;
  mesh.uvs.assign(mesh.positions.size(), Eigen::Vector2f(0.5f, 0.5f));
  options.texture = [](int, const Eigen::Vector2f& uv) { return Eigen::Vector3f(0.0f, uv.x(), 0.0f); };
  const RasterImage textured = Rasterize(cam, pose, twin, options);
  EXPECT_EQ(textured.color_rgb[3 * centre], 0);
  EXPECT_NEAR(textured.color_rgb[3 * centre + 1], 128, 3);
}

TEST(RasterizerTest, RenderDepthMatchesRasterize) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 10));
  const CameraModel cam = MakeCamera(160, 120, 170.0, 80, 60);
  std::mt19937 gen(3);
  const Rigid3 pose = RandomPose(gen, 160);
  const RasterImage image = Rasterize(cam, pose, twin);
  const std::vector<float> depth = RenderDepth(cam, pose, twin);
  ASSERT_EQ(depth.size(), image.depth.size());
  size_t covered = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    ASSERT_EQ(std::isinf(depth[i]), std::isinf(image.depth[i])) << i;
    if (std::isinf(depth[i])) continue;
    ++covered;
    ASSERT_NEAR(depth[i], image.depth[i], 1e-4f * image.depth[i]);
  }
  EXPECT_EQ(covered, image.CountPixels());
  EXPECT_GT(covered, 1000u);
}

TEST(RasterizerTest, WithoutTheExactResolveTheIdsAreTheSameAndTheDepthIsTheScans) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 10));
  const CameraModel cam = MakeCamera(160, 120, 170.0, 80, 60);
  std::mt19937 gen(21);
  RasterOptions fast;
  fast.exact_resolve = false;
  RasterImage reused;
  for (int k = 0; k < 4; ++k) {
    const Rigid3 pose = RandomPose(gen, 90 + 40 * k);
    const RasterImage exact = Rasterize(cam, pose, twin);
    RasterizeInto(cam, pose, twin, fast, &reused);
    ASSERT_EQ(reused.structure_id, exact.structure_id);
    ASSERT_EQ(reused.face_id, exact.face_id);
    EXPECT_TRUE(reused.bary.empty());
    size_t covered = 0;
    for (size_t i = 0; i < exact.depth.size(); ++i) {
      if (exact.structure_id[i] < 0) {
        ASSERT_TRUE(std::isinf(reused.depth[i]));
        continue;
      }
      ++covered;
      ASSERT_NEAR(reused.depth[i], exact.depth[i], 1e-4 * exact.depth[i]) << i;
    }
    EXPECT_GT(covered, 500u);
  }
  // Colour needs the exact resolve.
  fast.want_color = true;
  EXPECT_FALSE(fast.Check());
  EXPECT_THROW(RasterizeInto(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 90)), twin, fast,
                             &reused),
               std::invalid_argument);
}

TEST(RasterizerTest, RasterizeIntoAReusedImageEqualsAFreshOne) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 10));
  const CameraModel cam = MakeCamera(160, 120, 170.0, 80, 60);
  std::mt19937 gen(9);
  RasterImage reused;
  RasterOptions color;
  color.want_color = true;
  // Big and near, then small and off-centre, then nothing at all: stale pixels must not survive.
  const Rigid3 poses[] = {Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 60)),
                          Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-60, 30, 300)),
                          Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -100)), RandomPose(gen, 150)};
  for (const Rigid3& pose : poses) {
    RasterizeInto(cam, pose, twin, color, &reused);
    const RasterImage fresh = Rasterize(cam, pose, twin, color);
    ASSERT_EQ(reused.structure_id, fresh.structure_id);
    ASSERT_EQ(reused.face_id, fresh.face_id);
    ASSERT_EQ(reused.depth, fresh.depth);
    ASSERT_EQ(reused.bary, fresh.bary);
    ASSERT_EQ(reused.color_rgb, fresh.color_rgb);
    for (size_t i = 0; i < fresh.depth.size(); ++i) {
      if (fresh.structure_id[i] >= 0) continue;
      ASSERT_EQ(fresh.face_id[i], -1);
      ASSERT_TRUE(std::isinf(fresh.depth[i]));
      ASSERT_EQ(fresh.bary[i], Eigen::Vector2f::Zero());
    }
  }
  std::vector<float> depth;
  RenderDepthInto(cam, poses[0], twin, {}, &depth);
  RenderDepthInto(cam, poses[1], twin, {}, &depth);
  EXPECT_EQ(std::count_if(depth.begin(), depth.end(), [](float d) { return std::isfinite(d); }),
            static_cast<long>(Rasterize(cam, poses[1], twin).CountPixels()));
}

TEST(RasterizerTest, ThreadsRenderIndependently) {
  const PatientTwin twin = SingleStructureTwin(MakeEllipsoid(Eigen::Vector3d(40, 25, 20), 10));
  const CameraModel cam = MakeCamera(160, 120, 170.0, 80, 60);
  std::mt19937 gen(21);
  std::vector<Rigid3> poses;
  for (int k = 0; k < 4; ++k) poses.push_back(RandomPose(gen, 150));
  std::vector<RasterImage> expected;
  for (const Rigid3& pose : poses) expected.push_back(Rasterize(cam, pose, twin));
  std::vector<int> mismatches(poses.size(), 0);
  std::vector<std::thread> threads;
  for (size_t k = 0; k < poses.size(); ++k) {
    threads.emplace_back([&, k] {
      RasterImage image;
      for (int repeat = 0; repeat < 5; ++repeat) {
        RasterizeInto(cam, poses[k], twin, {}, &image);
        mismatches[k] += image.face_id != expected[k].face_id || image.depth != expected[k].depth;
      }
    });
  }
  for (auto& t : threads) t.join();
  for (size_t k = 0; k < poses.size(); ++k) EXPECT_EQ(mismatches[k], 0) << "thread " << k;
}

TEST(RasterizerTest, VisibilityOfAStructureBehindAnother) {
  PatientTwin twin = SingleStructureTwin(MakeBox(Eigen::Vector3d(60, 60, 10)), "parenchyma");
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.mesh = MakeBox(Eigen::Vector3d(10, 10, 10));
  twin.structures.push_back(tumour);
  const CameraModel cam = MakeCamera(160, 160, 200.0, 79.5, 79.5);
  auto place_tumour = [&](double x, double z) {
    PatientTwin t = twin;
    for (auto& p : t.structures[1].mesh.positions) p += Eigen::Vector3f(static_cast<float>(x), 0, static_cast<float>(z));
    return t;
  };
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 200));
  const StructureVisibility hidden = ComputeVisibility(cam, pose, place_tumour(0, 20), 1);
  EXPECT_GT(hidden.unoccluded_pixels, 50u);
  EXPECT_EQ(hidden.visible_pixels, 0u);
  EXPECT_EQ(hidden.fraction, 0.0);
  const StructureVisibility in_front = ComputeVisibility(cam, pose, place_tumour(0, -20), 1);
  EXPECT_EQ(in_front.fraction, 1.0);
  // Its centre is seen just behind the parenchyma's edge at x = 30: about half of it is hidden.
  const StructureVisibility half = ComputeVisibility(cam, pose, place_tumour(34, 20), 1);
  EXPECT_GT(half.fraction, 0.3);
  EXPECT_LT(half.fraction, 0.7);
  EXPECT_THROW(ComputeVisibility(cam, pose, twin, 5), std::out_of_range);
}

TEST(RasterizerTest, RejectsInvalidInput) {
  const PatientTwin twin = SingleStructureTwin(MakeBox(Eigen::Vector3d(10, 10, 10)));
  const CameraModel cam = MakeCamera(32, 32, 50, 16, 16);
  RasterOptions bad_near;
  bad_near.near_mm = 0;
  EXPECT_THROW(Rasterize(cam, Rigid3::Identity(), twin, bad_near), std::invalid_argument);
  CameraModel no_size = cam;
  no_size.width = 0;
  EXPECT_THROW(Rasterize(no_size, Rigid3::Identity(), twin), std::invalid_argument);
  RasterOptions bad_list;
  bad_list.structures = {3};
  EXPECT_THROW(Rasterize(cam, Rigid3::Identity(), twin, bad_list), std::out_of_range);
  PatientTwin broken = twin;
  broken.structures[0].mesh.faces[0][1] = 99;
  EXPECT_THROW(Rasterize(cam, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 50)), broken),
               std::out_of_range);
}

}  // namespace
}  // namespace twinlabel
