// Mesh I/O on files the tests write themselves: VTK legacy (ASCII/binary, old/5.1 layouts), PLY round trips,
// point lists, glTF node transforms, broken inputs; plus the units check.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>

#include "assets/mesh_io.h"
#include "assets/mesh_units.h"
#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("twinlabel_mesh_io_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }

  fs::path dir_;
};

// A 10 mm cube: 8 points (bit 0 -> x, bit 1 -> y, bit 2 -> z) and 6 outward counter-clockwise quads.
const float kCubePoints[8][3] = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {10, 10, 0},
                                 {0, 0, 10}, {10, 0, 10}, {0, 10, 10}, {10, 10, 10}};
const int kCubeQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};

std::string VtkHeader(const char* version, bool binary) {
  return std::string("# vtk DataFile Version ") + version + "\ntest cube\n" + (binary ? "BINARY" : "ASCII") +
         "\nDATASET POLYDATA\n";
}

std::string AsciiCube(bool new_layout) {
  std::ostringstream s;
  s << VtkHeader(new_layout ? "5.1" : "3.0", false) << "POINTS 8 float\n";
  for (const auto& p : kCubePoints) s << p[0] << " " << p[1] << " " << p[2] << "\n";
  if (new_layout) {
    s << "POLYGONS 7 24\nOFFSETS vtktypeint64\n";
    for (int i = 0; i <= 6; ++i) s << 4 * i << " ";
    s << "\nCONNECTIVITY vtktypeint64\n";
    for (const auto& q : kCubeQuads) s << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
  } else {
    s << "POLYGONS 6 30\n";
    for (const auto& q : kCubeQuads) s << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
  }
  return s.str();
}

void PutBigEndian(std::string* out, uint64_t bits, int bytes) {
  for (int b = bytes - 1; b >= 0; --b) out->push_back(static_cast<char>((bits >> (8 * b)) & 0xff));
}
void PutFloat(std::string* out, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  PutBigEndian(out, u, 4);
}

// The cube as big-endian binary, with normals and a METADATA block as VTK 9 writes them.
std::string BinaryCube(bool new_layout) {
  std::string s = VtkHeader(new_layout ? "5.1" : "4.2", true) + "POINTS 8 float\n";
  for (const auto& p : kCubePoints)
    for (float c : p) PutFloat(&s, c);
  s += "\nMETADATA\nINFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 17.32 \n\n";
  if (new_layout) {
    s += "POLYGONS 7 24\nOFFSETS vtktypeint64\n";
    for (int i = 0; i <= 6; ++i) PutBigEndian(&s, 4 * i, 8);
    s += "\nCONNECTIVITY vtktypeint64\n";
    for (const auto& q : kCubeQuads)
      for (int v : q) PutBigEndian(&s, v, 8);
  } else {
    s += "POLYGONS 6 30\n";
    for (const auto& q : kCubeQuads) {
      PutBigEndian(&s, 4, 4);
      for (int v : q) PutBigEndian(&s, v, 4);
    }
  }
  s += "\nPOINT_DATA 8\nNORMALS Normals float\n";
  for (const auto& p : kCubePoints) {
    const Eigen::Vector3f n = (Eigen::Vector3f(p[0], p[1], p[2]) - Eigen::Vector3f::Constant(5)).normalized();
    for (int c = 0; c < 3; ++c) PutFloat(&s, n[c]);
  }
  s += "\n";
  return s;
}

void ExpectCube(const TriangleMesh& mesh) {
  ASSERT_EQ(mesh.NumVertices(), 8u);
  EXPECT_EQ(mesh.NumFaces(), 12u);
  EXPECT_TRUE(mesh.IsWatertight());
  EXPECT_NEAR(mesh.SignedVolume(), 1000.0, 1e-3);  // outward faces give +10^3 mm^3
  EXPECT_NEAR(mesh.Bounds().Diagonal(), std::sqrt(300.0), 1e-4);
  for (int i = 0; i < 8; ++i)
    EXPECT_TRUE(mesh.positions[i].isApprox(Eigen::Vector3f(kCubePoints[i][0], kCubePoints[i][1], kCubePoints[i][2])));
  ASSERT_EQ(mesh.normals.size(), 8u);
}

TEST_F(MeshIoTest, VtkAsciiOldAndNewLayoutsGiveTheSameCube) {
  for (bool new_layout : {false, true}) {
    SCOPED_TRACE(new_layout ? "5.1 layout" : "old layout");
    StatusOr<TriangleMesh> mesh = LoadMesh(Write(new_layout ? "new.vtk" : "old.vtk", AsciiCube(new_layout)));
    ASSERT_TRUE(mesh.ok()) << mesh.status().message();
    ExpectCube(*mesh);
  }
}

TEST_F(MeshIoTest, VtkBinaryBigEndianBothLayoutsWithNormalsAndMetadata) {
  for (bool new_layout : {false, true}) {
    SCOPED_TRACE(new_layout ? "5.1 layout" : "old layout");
    StatusOr<TriangleMesh> mesh = LoadMesh(Write("bin.vtk", BinaryCube(new_layout)));
    ASSERT_TRUE(mesh.ok()) << mesh.status().message();
    ExpectCube(*mesh);
    // The file's normals are used as they are (pointing away from the cube centre).
    EXPECT_NEAR(mesh->normals[0].x(), -1.0f / std::sqrt(3.0f), 1e-5);
    EXPECT_NEAR(mesh->normals[7].z(), 1.0f / std::sqrt(3.0f), 1e-5);
  }
}

TEST_F(MeshIoTest, VtkTriangleStripsKeepOneOrientation) {
  std::string s = VtkHeader("3.0", false) + "POINTS 5 float\n0 0 0 0 10 0 10 0 0 10 10 0 20 0 0\n" +
                  "TRIANGLE_STRIPS 1 6\n5 0 1 2 3 4\n";
  StatusOr<TriangleMesh> mesh = LoadMesh(Write("strip.vtk", s));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  ASSERT_EQ(mesh->NumFaces(), 3u);
  for (const auto& f : mesh->faces) {
    const Eigen::Vector3f n =
        (mesh->positions[f[1]] - mesh->positions[f[0]]).cross(mesh->positions[f[2]] - mesh->positions[f[0]]);
    EXPECT_LT(n.z(), 0.0f);  // (0,0,0) (0,10,0) (10,0,0) turns clockwise seen from +z; every face agrees
  }
}

TEST_F(MeshIoTest, VtkRejectsNanOutOfRangeTruncatedAndHugeCounts) {
  struct Case {
    std::string name, content, expect;
  };
  const std::string base = VtkHeader("3.0", false);
  const Case cases[] = {
      {"nan.vtk", base + "POINTS 3 float\n0 0 0 nan 1 0 0 0 1\nPOLYGONS 1 4\n3 0 1 2\n", "non-finite"},
      {"inf.vtk", base + "POINTS 3 float\n0 0 0 1 inf 0 0 0 1\nPOLYGONS 1 4\n3 0 1 2\n", "non-finite"},
      {"range.vtk", base + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 7\n", "refers to point 7"},
      {"negative.vtk", base + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 -1 2\n", "refers to point"},
      {"noface.vtk", base + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\n", "point cloud"},
      {"huge.vtk", base + "POINTS 4000000000 float\n0 0 0\n", "too large"},
      {"bigcells.vtk", base + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 100000 400000\n3 0 1 2\n",
       "ends before"},
      {"badcount.vtk", base + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n9 0 1 2\n", "invalid point count"},
      {"grid.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\n", "only DATASET POLYDATA"},
      {"notvtk.vtk", "solid x\nendsolid\n", "not a VTK legacy file"},
      {"word.vtk", base + "POINTS 3 float\n0 0 zero 1 0 0 0 1 0\n", "is not a number"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = Write(c.name, c.content);
    StatusOr<TriangleMesh> mesh = LoadMesh(path);
    ASSERT_FALSE(mesh.ok());
    EXPECT_NE(mesh.status().message().find(path), std::string::npos) << mesh.status().message();
    EXPECT_NE(mesh.status().message().find(c.expect), std::string::npos) << mesh.status().message();
  }
  // A binary file cut in the middle of its points.
  std::string truncated = BinaryCube(false).substr(0, VtkHeader("4.2", true).size() + 40);
  StatusOr<TriangleMesh> mesh = LoadMesh(Write("truncated.vtk", truncated));
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.status().message().find("truncated"), std::string::npos) << mesh.status().message();
}

TEST_F(MeshIoTest, PointCloudsLoadOnlyThroughLoadPointCloud) {
  const std::string vtk = Write("points.vtk", VtkHeader("3.0", false) +
                                                  "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nVERTICES 3 6\n1 0 1 1 1 2\n");
  EXPECT_FALSE(LoadMesh(vtk).ok());
  StatusOr<TriangleMesh> cloud = LoadPointCloud(vtk);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  EXPECT_EQ(cloud->NumVertices(), 3u);
  EXPECT_EQ(cloud->NumFaces(), 0u);

  const std::string xyz = Write("cloud.xyz", "# x y z nx ny nz\n1 2 3 0 0 1\n4 5 6 0 1 0\n\n7,8,9,1,0,0\n");
  cloud = LoadPointCloud(xyz);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  ASSERT_EQ(cloud->NumVertices(), 3u);
  EXPECT_TRUE(cloud->positions[2].isApprox(Eigen::Vector3f(7, 8, 9)));
  ASSERT_EQ(cloud->normals.size(), 3u);
  EXPECT_TRUE(cloud->normals[1].isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_FALSE(LoadMesh(xyz).ok());

  StatusOr<TriangleMesh> bad = LoadPointCloud(Write("bad.xyz", "1 2 3\n4 5\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("line 2"), std::string::npos) << bad.status().message();
  bad = LoadPointCloud(Write("nan.xyz", "1 2 3\nnan 5 6\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("non-finite"), std::string::npos) << bad.status().message();

  // A mesh file is also a point set: its vertices, with normals from the faces.
  cloud = LoadPointCloud(Write("cube.vtk", AsciiCube(false)));
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  EXPECT_EQ(cloud->NumVertices(), 8u);
  EXPECT_EQ(cloud->normals.size(), 8u);
  EXPECT_EQ(cloud->NumFaces(), 0u);
}

// Sorted positions with their colours, to compare meshes whose loaders may reorder vertices.
std::vector<std::array<float, 6>> SortedVertices(const TriangleMesh& m) {
  std::vector<std::array<float, 6>> v;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Eigen::Vector3f c = m.colors.empty() ? Eigen::Vector3f::Zero() : m.colors[i];
    v.push_back({m.positions[i].x(), m.positions[i].y(), m.positions[i].z(), c.x(), c.y(), c.z()});
  }
  std::sort(v.begin(), v.end());
  return v;
}

TEST_F(MeshIoTest, PlyRoundTripBinaryAndAsciiWithNormalsAndColours) {
  TriangleMesh mesh = MakeUvSphere(25.0, 12, 7);
  mesh.ComputeVertexNormals();
  mesh.colors.resize(mesh.NumVertices());
  for (size_t i = 0; i < mesh.NumVertices(); ++i)
    mesh.colors[i] = Eigen::Vector3f(static_cast<float>(i % 5) / 4.0f, 0.5f, static_cast<float>(i % 3) / 2.0f);
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    const std::string path = (dir_ / (binary ? "b.ply" : "a.ply")).string();
    ASSERT_TRUE(SavePly(path, mesh, binary).ok());
    std::ifstream in(path, std::ios::binary);
    std::string header;
    std::getline(in, header);
    std::getline(in, header);
    EXPECT_EQ(header, binary ? "format binary_little_endian 1.0" : "format ascii 1.0");
    StatusOr<TriangleMesh> back = LoadMesh(path);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->NumVertices(), mesh.NumVertices());
    EXPECT_EQ(back->NumFaces(), mesh.NumFaces());
    EXPECT_TRUE(back->IsWatertight());
    EXPECT_NEAR(back->SignedVolume(), mesh.SignedVolume(), 1e-3 * mesh.SignedVolume());
    ASSERT_EQ(back->normals.size(), back->NumVertices());
    ASSERT_EQ(back->colors.size(), back->NumVertices());
    const auto a = SortedVertices(mesh);
    const auto b = SortedVertices(*back);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[i][k], b[i][k], 1e-4);
      for (int k = 3; k < 6; ++k) EXPECT_NEAR(a[i][k], b[i][k], 0.5 / 255.0 + 1e-6);  // uchar quantisation
    }
  }
}

TEST_F(MeshIoTest, BinaryPlyWhoseDataStartsWithAWhiteSpaceByte) {
  // -0.04f is 0xbd23d70a: its first little-endian byte is '\n', which assimp 5.2's PLY parser skipped (and then
  // crashed); the project's own PLY reader must read it exactly.
  const TriangleMesh box = MakeBox(Eigen::Vector3d(0.08, 0.05, 0.04));
  const std::string path = (dir_ / "small.ply").string();
  ASSERT_TRUE(SavePly(path, box, true).ok());
  StatusOr<TriangleMesh> back = LoadMesh(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->NumVertices(), 8u);
  EXPECT_EQ(back->faces, box.faces);
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(back->positions[i], box.positions[i]);
}

TEST_F(MeshIoTest, BigEndianPlyAndBrokenPlyFiles) {
  std::string big = "ply\nformat binary_big_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
                    "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                    "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : kCubePoints) {
    for (float c : p) PutFloat(&big, c);
    big += std::string("\xff\x80\x00", 3);
  }
  for (const auto& q : kCubeQuads) {
    big.push_back(4);
    for (int v : q) PutBigEndian(&big, v, 4);
  }
  StatusOr<TriangleMesh> cube = LoadMesh(Write("big.ply", big));
  ASSERT_TRUE(cube.ok()) << cube.status().message();
  ExpectCube(*cube);
  ASSERT_EQ(cube->colors.size(), 8u);
  EXPECT_TRUE(cube->colors[3].isApprox(Eigen::Vector3f(1.0f, 128.0f / 255.0f, 0.0f)));

  const std::string header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  struct Case {
    std::string name, content, expect;
  };
  const Case cases[] = {
      {"index.ply", header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "refers to vertex 5"},
      {"nan.ply", header + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "non-finite"},
      {"short.ply", header + "0 0 0\n1 0 0\n", "truncated"},
      {"huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 200000000\nproperty float x\n"
                   "property float y\nproperty float z\nend_header\n0000",
       "too short"},
      {"list.ply", header + "0 0 0\n1 0 0\n0 1 0\n2000 0 1 2\n", "invalid length"},
      {"noheader.ply", "solid\n", "not a PLY file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = Write(c.name, c.content);
    StatusOr<TriangleMesh> mesh = LoadMesh(path);
    ASSERT_FALSE(mesh.ok());
    EXPECT_NE(mesh.status().message().find(path), std::string::npos) << mesh.status().message();
    EXPECT_NE(mesh.status().message().find(c.expect), std::string::npos) << mesh.status().message();
  }
}

TEST_F(MeshIoTest, SavePlyReportsBadMeshAndBadFolder) {
  TriangleMesh mesh = MakeBox(Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(SavePly((dir_ / "missing" / "x.ply").string(), mesh).ok());
  mesh.positions[0].x() = std::nanf("");
  Status s = SavePly((dir_ / "nan.ply").string(), mesh);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("non-finite"), std::string::npos) << s.message();
}

TEST_F(MeshIoTest, MissingFileAndUnsupportedFormatsNameTheFile) {
  const std::string missing = (dir_ / "nothing.stl").string();
  StatusOr<TriangleMesh> mesh = LoadMesh(missing);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.status().message().find(missing), std::string::npos);
  const std::string vtp = Write("x.vtp", "<VTKFile/>");
  mesh = LoadMesh(vtp);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.status().message().find("VTK XML"), std::string::npos);
  const std::string garbage = Write("garbage.stl", std::string(100, '\x07'));
  mesh = LoadMesh(garbage);
  EXPECT_FALSE(mesh.ok());
}

std::string Base64(const std::string& bytes) {
  static const char* kChars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 2]);
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kChars[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kChars[v & 63] : '=';
  }
  return out;
}

// One triangle in an embedded buffer; `nodes` and `scene_nodes` are spliced into the document.
std::string TriangleGltf(const std::string& nodes, const std::string& scene_nodes, int count_override = 3) {
  std::string buffer;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) buffer.append(reinterpret_cast<const char*>(&f), 4);
  std::ostringstream s;
  s << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":)" << scene_nodes << R"(}],"nodes":)" << nodes
    << R"(,"meshes":[{"name":"tri","primitives":[{"attributes":{"POSITION":0},"material":0}]}],)"
    << R"("materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1.0]}}],)"
    << R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" << count_override
    << R"(,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],)"
    << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
    << R"("buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)" << Base64(buffer) << R"("}]})";
  return s.str();
}

TEST_F(MeshIoTest, GltfAppliesNodeTransformsThroughTheHierarchy) {
  // Root translates by (10, 0, 0); its child scales by 2; the mesh hangs on the child and on a rotated sibling.
  const std::string nodes =
      R"([{"translation":[10,0,0],"children":[1,2]},{"scale":[2,2,2],"mesh":0},)"
      R"({"rotation":[0,0,0.70710678,0.70710678],"mesh":0}])";
  StatusOr<std::vector<MeshPart>> parts = LoadMeshParts(Write("t.gltf", TriangleGltf(nodes, "[0]")));
  ASSERT_TRUE(parts.ok()) << parts.status().message();
  ASSERT_EQ(parts->size(), 2u);
  const TriangleMesh& scaled = (*parts)[0].mesh;
  EXPECT_TRUE(scaled.positions[1].isApprox(Eigen::Vector3f(12, 0, 0), 1e-5f));
  EXPECT_TRUE(scaled.positions[2].isApprox(Eigen::Vector3f(10, 2, 0), 1e-5f));
  const TriangleMesh& rotated = (*parts)[1].mesh;  // 90 degrees about z: (1,0,0) -> (0,1,0)
  EXPECT_NEAR(rotated.positions[1].x(), 10.0f, 1e-5);
  EXPECT_NEAR(rotated.positions[1].y(), 1.0f, 1e-5);
  EXPECT_TRUE((*parts)[0].has_color);
  EXPECT_TRUE((*parts)[0].color.isApprox(Eigen::Vector3f(0.2f, 0.4f, 0.6f)));
  EXPECT_EQ((*parts)[0].name, "tri");

  // A mirroring scale keeps the faces outward by flipping their winding.
  parts = LoadMeshParts(Write("m.gltf", TriangleGltf(R"([{"scale":[1,1,-1],"mesh":0}])", "[0]")));
  ASSERT_TRUE(parts.ok()) << parts.status().message();
  EXPECT_EQ((*parts)[0].mesh.faces[0][1], 2u);
}

TEST_F(MeshIoTest, GltfRejectsCyclesAndAccessorsPastTheBuffer) {
  StatusOr<std::vector<MeshPart>> parts =
      LoadMeshParts(Write("cycle.gltf", TriangleGltf(R"([{"children":[1]},{"children":[0],"mesh":0}])", "[0]")));
  ASSERT_FALSE(parts.ok());
  EXPECT_NE(parts.status().message().find("cycle"), std::string::npos) << parts.status().message();
  parts = LoadMeshParts(Write("long.gltf", TriangleGltf(R"([{"mesh":0}])", "[0]", 300000)));
  ASSERT_FALSE(parts.ok());
  EXPECT_NE(parts.status().message().find("long.gltf"), std::string::npos) << parts.status().message();
  parts = LoadMeshParts(Write("badnode.gltf", TriangleGltf(R"([{"mesh":0}])", "[5]")));
  EXPECT_FALSE(parts.ok());
}

TEST(MeshUnitsTest, SuggestsMetresCentimetresOrNothing) {
  auto box = [](double diagonal) {
    BoundingBox b;
    b.Extend(Eigen::Vector3d::Zero());
    b.Extend(Eigen::Vector3d::Constant(diagonal / std::sqrt(3.0)));
    return b;
  };
  UnitsCheck mm = CheckUnits(box(110.0));
  EXPECT_TRUE(mm.plausible_mm);
  EXPECT_EQ(mm.suggested_scale, 1.0);
  EXPECT_TRUE(mm.message.empty());
  UnitsCheck m = CheckUnits(box(0.11));
  EXPECT_FALSE(m.plausible_mm);
  EXPECT_EQ(m.suggested_unit, "m");
  EXPECT_EQ(m.suggested_scale, 1000.0);
  EXPECT_NE(m.message.find("scale by 1000"), std::string::npos) << m.message;
  UnitsCheck cm = CheckUnits(box(11.0));
  EXPECT_EQ(cm.suggested_unit, "cm");
  EXPECT_EQ(cm.suggested_scale, 10.0);
  UnitsCheck um = CheckUnits(box(110000.0));
  EXPECT_EQ(um.suggested_unit, "um");
  EXPECT_FALSE(CheckUnits(BoundingBox()).plausible_mm);
}

}  // namespace
}  // namespace twinlabel
