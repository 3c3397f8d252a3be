#include "labelling/bop_gt_info.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "assets/mesh_io.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
const std::string kLmo = std::string(TWINLABEL_SHARED_DATA_DIR) + "/bop-lmo-sample";

// Our rasterizer reproduces the BOP toolkit's bbox_obj of the real LM-O sample within 1 px.
TEST(BopGtInfo, ReproducesLmoBboxObj) {
  if (!fs::exists(kLmo)) GTEST_SKIP() << "needs ../shared/data/bop-lmo-sample";
  auto scene = ReadBopScene(kLmo + "/test/000002");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  std::map<int, PatientTwin> objects;
  for (const auto& e : fs::directory_iterator(kLmo + "/models_eval")) {
    if (e.path().extension() != ".ply") continue;
    const int obj_id = std::stoi(e.path().stem().string().substr(4));
    auto mesh = LoadMesh(e.path().string());
    ASSERT_TRUE(mesh.ok()) << mesh.status().message();
    PatientTwin t;
    t.structures.push_back({"obj", StructureRole::kOther, "", std::move(*mesh), {}, 1.f, true});
    objects[obj_id] = std::move(t);
  }
  ASSERT_EQ(objects.size(), 8u);
  int compared = 0;
  for (int im : {3, 8, 17, 27, 36}) {
    const auto cam = CameraModel::FromK(scene->camera.at(im).K, 640, 480);
    ASSERT_TRUE(cam.ok());
    const auto& gts = scene->gt.at(im);
    for (size_t k = 0; k < gts.size(); ++k) {
      const PatientTwin& twin = objects.at(gts[k].obj_id);
      const RasterImage alone = Rasterize(*cam, gts[k].cam_from_model, twin);
      const BopObjectMasks m = ComputeBopObject(*cam, gts[k].cam_from_model, twin, {0}, alone);
      const BopGtInfo& ref = scene->gt_info.at(im)[k];
      for (int i = 0; i < 4; ++i)
        EXPECT_LE(std::abs(m.info.bbox_obj[i] - ref.bbox_obj[i]), 1)
            << "image " << im << " object " << gts[k].obj_id << " bbox[" << i << "]";
      // Without occluders every pixel of the silhouette is visible.
      EXPECT_EQ(m.info.px_count_visib, m.info.px_count_all);
      // px_count_all of the toolkit counts the same silhouette (its renderer differs at edges only).
      EXPECT_NEAR(m.info.px_count_all, ref.px_count_all, 0.06 * ref.px_count_all + 20);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 40);
}

TEST(BopGtInfo, OccludedStructureHasLowVisibleFraction) {
  // A small box hidden behind a large one, both in one twin.
  PatientTwin twin;
  TriangleMesh front, back;
  auto box = [](float cx, float cy, float cz, float h) {
    TriangleMesh m;
    for (int i = 0; i < 8; ++i) m.positions.emplace_back(cx + (i & 1 ? h : -h), cy + (i & 2 ? h : -h), cz + (i & 4 ? h : -h));
    m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
               {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    return m;
  };
  twin.structures.push_back({"front", StructureRole::kParenchyma, "", box(0, 0, 0, 20), {}, 1.f, true});
  twin.structures.push_back({"back", StructureRole::kTumour, "", box(0, 0, 40, 5), {}, 1.f, true});
  auto cam = CameraModel::FromK((Eigen::Matrix3d() << 300, 0, 159.5, 0, 300, 119.5, 0, 0, 1).finished(), 320, 240);
  ASSERT_TRUE(cam.ok());
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 150));
  const RasterImage full = Rasterize(*cam, pose, twin);
  const BopObjectMasks hidden = ComputeBopObject(*cam, pose, twin, {1}, full);
  EXPECT_GT(hidden.info.px_count_all, 50);
  EXPECT_EQ(hidden.info.px_count_visib, 0);
  EXPECT_EQ(hidden.info.visib_fract, 0.0);
  EXPECT_EQ(hidden.info.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));
  const BopObjectMasks seen = ComputeBopObject(*cam, pose, twin, {0}, full);
  EXPECT_DOUBLE_EQ(seen.info.visib_fract, 1.0);
}

}  // namespace
}  // namespace twinlabel
