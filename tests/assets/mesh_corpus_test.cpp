// Mesh loaders against the third-party corpus in shared/data: every loader test file loads or fails with a clear
// message (none crashes), known answers for specific files, and the organ meshes (kidney, liver).
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "assets/mesh_io.h"
#include "assets/mesh_units.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

const fs::path kData = TWINLABEL_SHARED_DATA_DIR;

#define REQUIRE_DATA(sub)                                                                      \
  if (!fs::exists(kData / (sub))) GTEST_SKIP() << "shared test data not found: " << (kData / (sub))

std::string Path(const std::string& relative) { return (kData / relative).string(); }

bool IsMeshFile(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* e : {".stl", ".obj", ".ply", ".gltf", ".glb", ".vtk", ".off", ".fbx", ".dae", ".3mf"})
    if (ext == e) return true;
  return false;
}

TEST(MeshCorpusTest, EveryLoaderTestFileLoadsOrFailsWithAMessageNamingIt) {
  REQUIRE_DATA("assimp-testmodels");
  REQUIRE_DATA("tinygltf-models");
  size_t loaded = 0, failed = 0;
  for (const char* root : {"assimp-testmodels", "tinygltf-models"}) {
    for (const auto& entry : fs::recursive_directory_iterator(kData / root)) {
      if (!entry.is_regular_file() || !IsMeshFile(entry.path())) continue;
      const std::string path = entry.path().string();
      SCOPED_TRACE(path);
      StatusOr<std::vector<MeshPart>> parts = LoadMeshParts(path);
      if (parts.ok()) {
        ++loaded;
        ASSERT_FALSE(parts->empty());
        for (const MeshPart& part : *parts) {
          EXPECT_TRUE(part.mesh.Validate(true).ok());
          EXPECT_GT(part.mesh.NumFaces(), 0u);
          EXPECT_EQ(part.mesh.normals.size(), part.mesh.NumVertices());
        }
      } else {
        ++failed;
        EXPECT_NE(parts.status().message().find(path), std::string::npos) << parts.status().message();
        EXPECT_GT(parts.status().message().size(), path.size() + 5) << parts.status().message();
      }
      StatusOr<TriangleMesh> cloud = LoadPointCloud(path);
      if (cloud.ok()) {
        EXPECT_GT(cloud->NumVertices(), 0u);
        EXPECT_EQ(cloud->NumFaces(), 0u);
      } else {
        EXPECT_NE(cloud.status().message().find(path), std::string::npos) << cloud.status().message();
      }
      if (parts.ok()) {
        EXPECT_TRUE(cloud.ok()) << "a loadable mesh must also load as a point set";
      }
    }
  }
  // 96 files in the corpus, of which 59 are mesh files; about two thirds are valid.
  EXPECT_GE(loaded, 35u);
  EXPECT_GE(failed, 15u);
}

TEST(MeshCorpusTest, BrokenFilesFailForTheRightReason) {
  REQUIRE_DATA("assimp-testmodels");
  REQUIRE_DATA("tinygltf-models");
  const std::map<std::string, std::string> expected = {
      {"assimp-testmodels/glTF2/IndexOutOfRange/IndexOutOfRange.gltf", "out of range"},
      {"assimp-testmodels/glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", "out of range"},
      {"assimp-testmodels/glTF2/MissingBin/BoxTextured.gltf", "BoxTextured0.bin"},
      {"assimp-testmodels/glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "non-finite"},
      {"assimp-testmodels/glTF2/RecursiveNodes/RecursiveNodes.gltf", "cycle"},
      {"assimp-testmodels/glTF2/TestNoRootNode/SceneWithoutNodes.gltf", "no meshes"},
      {"assimp-testmodels/glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_01.gltf", "no triangle"},
      {"assimp-testmodels/OBJ/point_cloud.obj", "point cloud"},
      {"assimp-testmodels/PLY/points.ply", "point cloud"},
      {"tinygltf-models/BoundsChecking/invalid-buffer-view-index.gltf", "bufferView"},
      {"tinygltf-models/BoundsChecking/invalid-primitive-indices.gltf", "out of bounds"},
      {"tinygltf-models/BoundsChecking/integer-out-of-bounds.gltf", "byteLength"},
      {"tinygltf-models/BoundsChecking/invalid-buffer-index.gltf", "cannot read glTF"},
      // Its image URI decodes to the model's own folder, which is no longer read as a file (tinygltf's reader
      // asked for the folder's "size" in bytes and ran out of memory); the model then simply has no meshes.
      {"tinygltf-models/tests/issue-416.gltf", "no meshes"},
  };
  for (const auto& [file, reason] : expected) {
    SCOPED_TRACE(file);
    StatusOr<TriangleMesh> mesh = LoadMesh(Path(file));
    ASSERT_FALSE(mesh.ok());
    EXPECT_NE(mesh.status().message().find(reason), std::string::npos) << mesh.status().message();
  }
}

TEST(MeshCorpusTest, SpiderAsciiAndBinaryStlAgree) {
  REQUIRE_DATA("assimp-testmodels/STL");
  StatusOr<TriangleMesh> ascii = LoadMesh(Path("assimp-testmodels/STL/Spider_ascii.stl"));
  StatusOr<TriangleMesh> binary = LoadMesh(Path("assimp-testmodels/STL/Spider_binary.stl"));
  ASSERT_TRUE(ascii.ok()) << ascii.status().message();
  ASSERT_TRUE(binary.ok()) << binary.status().message();
  EXPECT_EQ(ascii->NumFaces(), 1368u);
  EXPECT_EQ(binary->NumFaces(), 1368u);
  EXPECT_EQ(ascii->NumVertices(), binary->NumVertices());
  EXPECT_LT(ascii->NumVertices(), 3 * 1368u);  // corners are welded once the per-face normals are dropped
  EXPECT_TRUE(ascii->Bounds().min.isApprox(binary->Bounds().min, 1e-5));
  EXPECT_TRUE(ascii->Bounds().max.isApprox(binary->Bounds().max, 1e-5));
  EXPECT_NEAR(ascii->SurfaceArea(), binary->SurfaceArea(), 1e-4 * binary->SurfaceArea());
}

TEST(MeshCorpusTest, BoxesHaveTheirKnownCounts) {
  REQUIRE_DATA("assimp-testmodels");
  StatusOr<TriangleMesh> box = LoadMesh(Path("assimp-testmodels/OBJ/box.obj"));
  ASSERT_TRUE(box.ok()) << box.status().message();
  EXPECT_EQ(box->NumVertices(), 8u);
  EXPECT_EQ(box->NumFaces(), 12u);
  EXPECT_TRUE(box->IsWatertight());
  EXPECT_NEAR(std::abs(box->SignedVolume()), 1.0, 1e-6);
  for (const char* file : {"assimp-testmodels/PLY/cube.ply", "assimp-testmodels/PLY/cube_binary.ply"}) {
    SCOPED_TRACE(file);
    StatusOr<TriangleMesh> cube = LoadMesh(Path(file));
    ASSERT_TRUE(cube.ok()) << cube.status().message();
    EXPECT_EQ(cube->NumVertices(), 8u);
    EXPECT_EQ(cube->NumFaces(), 12u);
    EXPECT_TRUE(cube->IsWatertight());
  }
  // BoxTextured: the same box as separate .gltf + .bin, embedded data URIs, and binary .glb.
  std::vector<TriangleMesh> boxes;
  for (const char* file : {"assimp-testmodels/glTF2/BoxTextured-glTF/BoxTextured.gltf",
                           "assimp-testmodels/glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf",
                           "assimp-testmodels/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb"}) {
    SCOPED_TRACE(file);
    StatusOr<std::vector<MeshPart>> parts = LoadMeshParts(Path(file));
    ASSERT_TRUE(parts.ok()) << parts.status().message();
    ASSERT_EQ(parts->size(), 1u);
    EXPECT_EQ(parts->front().mesh.NumVertices(), 24u);
    EXPECT_EQ(parts->front().mesh.NumFaces(), 12u);
    EXPECT_EQ(parts->front().mesh.uvs.size(), 24u);
    EXPECT_TRUE(parts->front().has_color);
    EXPECT_NEAR(std::abs(parts->front().mesh.SignedVolume()), 1.0, 1e-5);
    boxes.push_back(parts->front().mesh);
  }
  for (size_t i = 1; i < boxes.size(); ++i) {
    EXPECT_TRUE(boxes[i].Bounds().min.isApprox(boxes[0].Bounds().min, 1e-6));
    EXPECT_TRUE(boxes[i].Bounds().max.isApprox(boxes[0].Bounds().max, 1e-6));
  }
}

TEST(MeshCorpusTest, GltfPrimitiveModesAndMaterials) {
  REQUIRE_DATA("assimp-testmodels/glTF2/glTF-Asset-Generator");
  const std::string dir = "assimp-testmodels/glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/";
  // 04 triangles, 05 strip, 06 fan (each a two-triangle square); 00 points.
  for (const char* file : {"Mesh_PrimitiveMode_04.gltf", "Mesh_PrimitiveMode_05.gltf", "Mesh_PrimitiveMode_06.gltf"}) {
    SCOPED_TRACE(file);
    StatusOr<TriangleMesh> mesh = LoadMesh(Path(dir + file));
    ASSERT_TRUE(mesh.ok()) << mesh.status().message();
    EXPECT_EQ(mesh->NumFaces(), 2u);
    EXPECT_NEAR(mesh->SurfaceArea(), 1.0, 1e-5);
  }
  EXPECT_FALSE(LoadMesh(Path(dir + "Mesh_PrimitiveMode_00.gltf")).ok());
  StatusOr<TriangleMesh> points = LoadPointCloud(Path(dir + "Mesh_PrimitiveMode_00.gltf"));
  ASSERT_TRUE(points.ok()) << points.status().message();
  EXPECT_EQ(points->NumVertices(), 1024u);

  REQUIRE_DATA("tinygltf-models");
  StatusOr<std::vector<MeshPart>> box = LoadMeshParts(Path("tinygltf-models/box01.glb"));
  ASSERT_TRUE(box.ok()) << box.status().message();
  ASSERT_TRUE(box->front().has_color);
  EXPECT_TRUE(box->front().color.isApprox(Eigen::Vector3f(0.5f, 0.5f, 0.5f), 1e-4f));
  // A sparse accessor substitutes vertex values; the cube stays bounded and finite.
  StatusOr<TriangleMesh> sparse = LoadMesh(Path("tinygltf-models/SparseMorphTargets-issue280/singleBlendshapeCube_sparse.glb"));
  ASSERT_TRUE(sparse.ok()) << sparse.status().message();
  EXPECT_EQ(sparse->NumFaces(), 12u);
}

TEST(MeshCorpusTest, PointCloudFilesLoadAsPointSets) {
  REQUIRE_DATA("assimp-testmodels");
  StatusOr<TriangleMesh> ply = LoadPointCloud(Path("assimp-testmodels/PLY/points.ply"));
  ASSERT_TRUE(ply.ok()) << ply.status().message();
  EXPECT_EQ(ply->NumVertices(), 4u);
  StatusOr<TriangleMesh> obj = LoadPointCloud(Path("assimp-testmodels/OBJ/point_cloud.obj"));
  ASSERT_TRUE(obj.ok()) << obj.status().message();
  EXPECT_EQ(obj->NumVertices(), 3u);
}

TEST(MeshCorpusTest, KidneyAndTumourVtkLoad) {
  REQUIRE_DATA("sks-kidney-models");
  StatusOr<TriangleMesh> kidney = LoadMesh(Path("sks-kidney-models/kidney.vtk"));
  ASSERT_TRUE(kidney.ok()) << kidney.status().message();
  EXPECT_EQ(kidney->NumVertices(), 8905u);
  EXPECT_EQ(kidney->NumFaces(), 17794u);
  // A kidney is about 110-140 mm across: millimetres, no units warning.
  const double diagonal = kidney->Bounds().Diagonal();
  EXPECT_GT(diagonal, 100.0);
  EXPECT_LT(diagonal, 160.0);
  EXPECT_TRUE(CheckUnits(kidney->Bounds()).plausible_mm);
  EXPECT_GT(std::abs(kidney->SignedVolume()), 1e5);  // ~150 cm^3

  // The tumours exist as binary VTK (with cell field data) and as binary PLY: same mesh.
  StatusOr<TriangleMesh> tumours = LoadMesh(Path("sks-kidney-models/tumors.vtk"));
  StatusOr<TriangleMesh> tumour_ply = LoadMesh(Path("sks-kidney-models/Tumor.ply"));
  ASSERT_TRUE(tumours.ok()) << tumours.status().message();
  ASSERT_TRUE(tumour_ply.ok()) << tumour_ply.status().message();
  EXPECT_EQ(tumours->NumVertices(), 4943u);
  EXPECT_EQ(tumours->NumFaces(), 10000u);
  EXPECT_EQ(tumour_ply->NumVertices(), 4943u);
  EXPECT_EQ(tumour_ply->NumFaces(), 10000u);
}

TEST(MeshCorpusTest, EveryLiverStructureVtkLoads) {
  REQUIRE_DATA("sks-liver-models");
  const std::map<std::string, std::pair<size_t, size_t>> counts = {
      {"liver", {10012, 20000}},       {"portal_vein", {4994, 9980}},   {"hepatic_veins", {7302, 14600}},
      {"arteries", {7016, 14028}},     {"gastric_vein", {1045, 2086}},  {"biliary_tract", {471, 938}},
      {"gallbladder", {1467, 2930}},   {"liver_tumours", {2028, 4052}}, {"liver_cysts", {4750, 9408}}};
  for (const auto& [name, vf] : counts) {
    SCOPED_TRACE(name);
    StatusOr<TriangleMesh> mesh = LoadMesh(Path("sks-liver-models/" + name + ".vtk"));
    ASSERT_TRUE(mesh.ok()) << mesh.status().message();
    EXPECT_EQ(mesh->NumVertices(), vf.first);
    EXPECT_EQ(mesh->NumFaces(), vf.second);
    EXPECT_EQ(mesh->normals.size(), mesh->NumVertices());  // POINT_DATA NORMALS read from the file
    EXPECT_TRUE(mesh->IsWatertight());
  }
  StatusOr<TriangleMesh> ply = LoadMesh(Path("sks-liver-models/liver.ply"));
  ASSERT_TRUE(ply.ok()) << ply.status().message();
  EXPECT_EQ(ply->NumVertices(), 2002u);
}

TEST(MeshCorpusTest, BunnyInMetresGetsAUnitsSuggestion) {
  REQUIRE_DATA("stanford-bunny");
  StatusOr<TriangleMesh> bunny = LoadMesh(Path("stanford-bunny/bunny_opencv_viz.ply"));
  ASSERT_TRUE(bunny.ok()) << bunny.status().message();
  EXPECT_EQ(bunny->NumFaces(), 3851u);
  const UnitsCheck check = CheckUnits(bunny->Bounds());
  EXPECT_FALSE(check.plausible_mm);
  EXPECT_EQ(check.suggested_scale, 1000.0);
}

}  // namespace
}  // namespace twinlabel
