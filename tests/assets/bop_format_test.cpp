#include "assets/bop_format.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
const std::string kLmo = std::string(TWINLABEL_SHARED_DATA_DIR) + "/bop-lmo-sample";

#define REQUIRE_LMO() \
  if (!fs::exists(kLmo)) GTEST_SKIP() << "needs ../shared/data/bop-lmo-sample"

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("twinlabel_bop_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

TEST(BopFormat, ReadsTheLmoScene) {
  REQUIRE_LMO();
  auto scene = ReadBopScene(kLmo + "/test/000002");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  EXPECT_EQ(scene->camera.size(), 200u);
  EXPECT_EQ(scene->gt.at(3).size(), 8u);
  EXPECT_NEAR(scene->camera.at(3).K(0, 0), 572.4114, 1e-9);
  EXPECT_NEAR(scene->camera.at(3).K(1, 2), 242.04899, 1e-9);
  const BopGt& g = scene->gt.at(3)[0];
  EXPECT_EQ(g.obj_id, 1);
  // LM-O rotations are orthonormal only to ~3e-4; Rigid3 stores the nearest rotation (SVD).
  EXPECT_NEAR(g.cam_from_model.RotationMatrix()(0, 1), 0.47867615, 3e-4);
  EXPECT_NEAR(g.cam_from_model.translation.z(), 1112.83112737, 1e-6);
  const BopGtInfo& info = scene->gt_info.at(3)[0];
  EXPECT_EQ(info.bbox_obj, (std::array<int, 4>{388, 164, 34, 45}));
  EXPECT_EQ(info.px_count_visib, 225);
}

TEST(BopFormat, WriteThenReadGivesIdenticalPoses) {
  REQUIRE_LMO();
  auto scene = ReadBopScene(kLmo + "/test/000002");
  ASSERT_TRUE(scene.ok());
  const fs::path out = TempDir("scene");
  ASSERT_TRUE(WriteBopScene(out.string(), *scene).ok());
  auto back = ReadBopScene(out.string());
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->gt.size(), scene->gt.size());
  for (const auto& [im, list] : scene->gt) {
    ASSERT_EQ(back->gt.at(im).size(), list.size());
    for (size_t i = 0; i < list.size(); ++i) {
      EXPECT_EQ(back->gt.at(im)[i].obj_id, list[i].obj_id);
      EXPECT_TRUE(back->gt.at(im)[i].cam_from_model.IsApprox(list[i].cam_from_model, 1e-12, 1e-9));
    }
  }
  EXPECT_EQ(back->gt_info.at(17)[2].bbox_visib, scene->gt_info.at(17)[2].bbox_visib);
  EXPECT_EQ(back->camera.at(36).K, scene->camera.at(36).K);
  fs::remove_all(out);
}

TEST(BopFormat, Bop19CsvMatchesSceneGtAndRoundTrips) {
  REQUIRE_LMO();
  auto rows = ReadBop19Csv(kLmo + "/bop_toolkit_results_csv/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv");
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_EQ(rows->size(), 1445u);  // 1445 data rows after the header
  auto scene = ReadBopScene(kLmo + "/test/000002");
  ASSERT_TRUE(scene.ok());
  int compared = 0;
  for (const Bop19Result& r : *rows) {
    if (r.scene_id != 2 || r.im_id != 3) continue;
    for (const BopGt& g : scene->gt.at(3))
      if (g.obj_id == r.obj_id) {
        EXPECT_TRUE(g.cam_from_model.IsApprox(r.cam_from_model, 1e-6, 1e-5));
        ++compared;
      }
  }
  EXPECT_EQ(compared, 8);
  const fs::path out = TempDir("csv");
  ASSERT_TRUE(WriteBop19Csv((out / "r.csv").string(), *rows).ok());
  auto back = ReadBop19Csv((out / "r.csv").string());
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), rows->size());
  EXPECT_TRUE((*back)[100].cam_from_model.IsApprox((*rows)[100].cam_from_model, 1e-12, 1e-9));
  fs::remove_all(out);
}

TEST(BopFormat, ModelsInfoAndDiameter) {
  TriangleMesh box;
  for (int i = 0; i < 8; ++i)
    box.positions.emplace_back(i & 1 ? 30.f : -30.f, i & 2 ? 20.f : -20.f, i & 4 ? 10.f : -10.f);
  box.faces = {{0, 1, 2}};
  const BopModelInfo info = ComputeBopModelInfo(box);
  EXPECT_NEAR(info.diameter, std::sqrt(60.0 * 60 + 40 * 40 + 20 * 20), 1e-5);
  EXPECT_NEAR(info.min.x(), -30, 1e-6);
  EXPECT_NEAR(info.size.y(), 40, 1e-6);
  const fs::path out = TempDir("models");
  ASSERT_TRUE(WriteBopModelsInfo((out / "models_info.json").string(), {{1, info}}).ok());
  auto back = ReadBopModelsInfo((out / "models_info.json").string());
  ASSERT_TRUE(back.ok());
  EXPECT_DOUBLE_EQ(back->at(1).diameter, info.diameter);
  fs::remove_all(out);
}

TEST(BopFormat, MalformedInputsGiveMessages) {
  const fs::path dir = TempDir("bad");
  EXPECT_FALSE(ReadBopScene(dir.string()).ok());
  { std::ofstream(dir / "scene_camera.json") << "{\"1\": {\"cam_K\": [1,2]}}"; }
  { std::ofstream(dir / "scene_gt.json") << "{}"; }
  auto s = ReadBopScene(dir.string());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("malformed"), std::string::npos);
  { std::ofstream(dir / "r.csv") << "a,b\n"; }
  EXPECT_FALSE(ReadBop19Csv((dir / "r.csv").string()).ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace twinlabel
