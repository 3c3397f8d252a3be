// The BOP export checked by an independent reader: tools/check_bop_layout.py (Python standard library only, its
// own PNG decoder) must accept our export and the real LM-O sample, and must reject a corrupted copy.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "labelling/dataset_export.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

struct CheckRun {
  int code = -1;
  std::string out;
};

CheckRun Check(const fs::path& dir, const std::string& options = "") {
  const std::string cmd = "python3 '" + std::string(TWINLABEL_SOURCE_DIR) + "/tools/check_bop_layout.py' '" +
                          dir.string() + "' " + options + " 2>&1";
  CheckRun r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool HavePython() { return std::system("python3 -c 'import json, zlib' >/dev/null 2>&1") == 0; }

TEST(BopLayoutCheck, OurExportPassesAndACorruptedCopyFails) {
  if (!HavePython()) GTEST_SKIP() << "python3 not found";
  testing::SynthProject project = testing::MakeSynthProject("bop_check");
  DatasetExportOptions o;
  o.format = ExportFormat::kBop;
  o.bop_per_structure = true;
  o.out_dir = (project.dir / "bop").string();
  o.filter.stride = 6;
  Job job;
  auto exported = ExportDataset(*project.store, o, job);
  ASSERT_TRUE(exported.ok()) << exported.status().message();
  const CheckRun good = Check(project.dir / "bop");
  EXPECT_EQ(good.code, 0) << good.out;
  EXPECT_NE(good.out.find("ok: 1 scenes, 4 images"), std::string::npos) << good.out;
  EXPECT_EQ(good.out.find(" 0 masks"), std::string::npos) << "the masks were not checked: " << good.out;

  // Corrupt: a scaled rotation and a missing visible-mask file.
  fs::path scene;
  for (const auto& e : fs::directory_iterator(project.dir / "bop" / "train")) scene = e.path();
  ASSERT_FALSE(scene.empty());
  nlohmann::json gt;
  std::ifstream(scene / "scene_gt.json") >> gt;
  const std::string first = gt.begin().key();
  for (auto& v : gt[first][0]["cam_R_m2c"]) v = v.get<double>() * 1.01;
  std::ofstream(scene / "scene_gt.json") << gt.dump();
  fs::path mask;
  for (const auto& e : fs::directory_iterator(scene / "mask_visib")) mask = e.path();
  ASSERT_FALSE(mask.empty());
  fs::remove(mask);
  const CheckRun bad = Check(project.dir / "bop");
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("cam_R_m2c is not a rotation"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find(mask.filename().string()), std::string::npos) << bad.out;
  fs::remove_all(project.dir);
}

TEST(BopLayoutCheck, TheRealLmoSamplePasses) {
  if (!HavePython()) GTEST_SKIP() << "python3 not found";
  const fs::path lmo = fs::path(TWINLABEL_SHARED_DATA_DIR) / "bop-lmo-sample";
  if (!fs::exists(lmo / "camera.json")) GTEST_SKIP() << "shared data not found: " << lmo;
  // The published ground truth is rounded (rotations orthonormal to ~1e-2) and the sample holds a subset of files.
  const CheckRun r = Check(lmo, "--rotation-tolerance 0.02 --partial");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("ok: 1 scenes, 200 images"), std::string::npos) << r.out;
  EXPECT_EQ(Check(lmo).code, 1) << "the strict default must notice the rounded rotations";
}

}  // namespace
}  // namespace twinlabel
