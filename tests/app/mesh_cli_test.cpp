// `twinlabel info MESH|TWIN --json` on the shared kidney model and on a twin folder the test saves itself.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/twin_io.h"
#include "core/mesh_primitives.h"
#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::testing::CliResult;

TEST(MeshCliTest, InfoJsonDescribesTheKidneyMesh) {
  const fs::path kidney = fs::path(TWINLABEL_SHARED_DATA_DIR) / "sks-kidney-models" / "kidney.vtk";
  if (!fs::exists(kidney)) GTEST_SKIP() << "shared test data not found: " << kidney;
  const twinlabel::testing::TestDir scratch("mesh_cli");
  const CliResult run = twinlabel::testing::RunTwinlabel("info " + kidney.string() + " --json", scratch.path());
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  EXPECT_EQ(doc["kind"], "mesh");
  EXPECT_EQ(doc["vertices"], 8905);
  EXPECT_EQ(doc["faces"], 17794);
  ASSERT_EQ(doc["structures"].size(), 1u);
  EXPECT_EQ(doc["structures"][0]["role"], "parenchyma");
  EXPECT_GT(doc["diagonal_mm"].get<double>(), 100.0);
  EXPECT_LT(doc["diagonal_mm"].get<double>(), 160.0);
  EXPECT_EQ(doc["units_hint"]["plausible_mm"], true);
  EXPECT_EQ(doc["bbox_mm"]["size"].size(), 3u);
  EXPECT_TRUE(doc["watertight"].is_boolean());
}

TEST(MeshCliTest, InfoJsonDescribesASavedTwinFolderAndFailsOnBadFiles) {
  const twinlabel::testing::TestDir scratch("mesh_cli");
  const fs::path dir = scratch.path() / "twin";
  twinlabel::PatientTwin twin;
  twin.name = "box twin";
  twinlabel::TwinStructure s;
  s.name = "kidney";
  s.role = twinlabel::StructureRole::kParenchyma;
  s.mesh = twinlabel::MakeBox(Eigen::Vector3d(80, 50, 40));
  twin.structures.push_back(s);
  ASSERT_TRUE(twinlabel::SaveTwin(dir.string(), twin).ok());
  const CliResult run = twinlabel::testing::RunTwinlabel("info " + dir.string() + " --json", scratch.path());
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  EXPECT_EQ(doc["kind"], "twin");
  EXPECT_EQ(doc["name"], "box twin");
  EXPECT_EQ(doc["faces"], 12);
  EXPECT_EQ(doc["watertight"], true);
  EXPECT_NEAR(doc["volume_mm3"].get<double>(), 80.0 * 50 * 40, 1e-3);
  EXPECT_NEAR(doc["bbox_mm"]["size"][0].get<double>(), 80.0, 1e-4);

  std::FILE* f = std::fopen((dir / "broken.stl").string().c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("solid broken\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n", f);
  std::fclose(f);
  const CliResult broken = twinlabel::testing::RunTwinlabel("info " + (dir / "broken.stl").string() + " --json", scratch.path());
  EXPECT_EQ(broken.code, 1);
  EXPECT_FALSE(broken.err.empty());
}

}  // namespace
