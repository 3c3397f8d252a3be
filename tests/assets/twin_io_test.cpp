// Twin loading and saving: twin.json round trip, path escapes, units, folders of meshes with role guesses, and
// the scikit-surgery colours.txt / patient_defaults.json conventions on the shared liver and kidney models.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "assets/mesh_io.h"
#include "assets/twin_io.h"
#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

const fs::path kData = TWINLABEL_SHARED_DATA_DIR;

class TwinIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("twinlabel_twin_io_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const fs::path& relative, const std::string& content) {
    const fs::path p = dir_ / relative;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << content;
    return p.string();
  }

  fs::path dir_;
};

PatientTwin MakeKidneyTwin() {
  PatientTwin twin;
  twin.name = "patient 7";
  TwinStructure kidney;
  kidney.name = "parenchyma";
  kidney.role = StructureRole::kParenchyma;
  kidney.mesh = MakeEllipsoid(Eigen::Vector3d(55, 30, 25), 4);
  kidney.color = Eigen::Vector3f(0.8f, 0.4f, 0.3f);
  kidney.opacity = 0.5f;
  TwinStructure tumour;
  tumour.name = "tumour 1";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeUvSphere(12.0, 16, 8);
  for (auto& p : tumour.mesh.positions) p += Eigen::Vector3f(30, 10, 5);
  tumour.color = Eigen::Vector3f(1.0f, 0.9f, 0.1f);
  tumour.visible = false;
  twin.structures = {kidney, tumour};
  twin.prototype_from_twin = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                                    Eigen::Vector3d(4, -5, 6));
  return twin;
}

TEST_F(TwinIoTest, TwinJsonRoundTrip) {
  const PatientTwin twin = MakeKidneyTwin();
  StatusOr<std::string> json = SaveTwin((dir_ / "out").string(), twin);
  ASSERT_TRUE(json.ok()) << json.status().message();
  EXPECT_EQ(fs::path(*json).filename(), "twin.json");
  EXPECT_TRUE(fs::exists(dir_ / "out" / "parenchyma.ply"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "tumour_1.ply"));
  for (const std::string& path : {*json, (dir_ / "out").string()}) {
    SCOPED_TRACE(path);
    TwinLoadReport report;
    StatusOr<PatientTwin> back = LoadTwin(path, TwinLoadOptions(), &report);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(report.source_kind, "twin.json");
    EXPECT_TRUE(report.units.plausible_mm);
    EXPECT_TRUE(report.warnings.empty());
    EXPECT_EQ(back->name, twin.name);
    ASSERT_EQ(back->structures.size(), 2u);
    for (size_t i = 0; i < 2; ++i) {
      const TwinStructure& a = twin.structures[i];
      const TwinStructure& b = back->structures[i];
      EXPECT_EQ(b.name, a.name);
      EXPECT_EQ(b.role, a.role);
      EXPECT_TRUE(b.color.isApprox(a.color, 1e-6f));
      EXPECT_FLOAT_EQ(b.opacity, a.opacity);
      EXPECT_EQ(b.visible, a.visible);
      EXPECT_EQ(b.mesh.NumVertices(), a.mesh.NumVertices());
      EXPECT_EQ(b.mesh.NumFaces(), a.mesh.NumFaces());
      EXPECT_NEAR(b.mesh.SignedVolume(), a.mesh.SignedVolume(), 1e-4 * a.mesh.SignedVolume());
      EXPECT_TRUE(b.mesh.Bounds().min.isApprox(a.mesh.Bounds().min, 1e-5));
    }
    ASSERT_TRUE(back->prototype_from_twin.has_value());
    EXPECT_LT(back->prototype_from_twin->rotation.angularDistance(twin.prototype_from_twin->rotation), 1e-9);
    EXPECT_TRUE(back->prototype_from_twin->translation.isApprox(twin.prototype_from_twin->translation, 1e-12));
  }
}

TEST_F(TwinIoTest, PathsEscapingTheFolderAreRejectedUnlessAllowed) {
  ASSERT_TRUE(SavePly((dir_ / "outside.ply").string(), MakeBox(Eigen::Vector3d(50, 40, 30))).ok());
  const std::string climbing =
      Write("twin/a.twin.json", R"({"structures": [{"name": "kidney", "file": "../outside.ply"}]})");
  StatusOr<PatientTwin> twin = LoadTwin(climbing);
  ASSERT_FALSE(twin.ok());
  EXPECT_NE(twin.status().message().find(".."), std::string::npos) << twin.status().message();
  EXPECT_NE(twin.status().message().find("a.twin.json"), std::string::npos) << twin.status().message();

  const std::string absolute = Write("twin/b.twin.json", R"({"structures": [{"file": ")" +
                                                             (dir_ / "outside.ply").string() + R"("}]})");
  twin = LoadTwin(absolute);
  ASSERT_FALSE(twin.ok());
  EXPECT_NE(twin.status().message().find("absolute"), std::string::npos) << twin.status().message();

  TwinLoadOptions allow;
  allow.allow_outside_paths = true;
  for (const std::string& path : {climbing, absolute}) {
    twin = LoadTwin(path, allow);
    ASSERT_TRUE(twin.ok()) << twin.status().message();
    EXPECT_EQ(twin->structures[0].mesh.NumFaces(), 12u);
  }
  EXPECT_EQ(LoadTwin(climbing, allow)->structures[0].role, StructureRole::kParenchyma);  // guessed from "kidney"
}

TEST_F(TwinIoTest, BadDescriptionsGiveActionableMessages) {
  ASSERT_TRUE(SavePly((dir_ / "k.ply").string(), MakeBox(Eigen::Vector3d(50, 40, 30))).ok());
  struct Case {
    const char* file;
    std::string json, expect;
  };
  const Case cases[] = {
      {"broken.twin.json", "{\"structures\": [", "not valid JSON"},
      {"empty.twin.json", R"({"structures": []})", "non-empty"},
      {"nofile.twin.json", R"({"structures": [{"name": "x"}]})", "\"file\""},
      {"missing.twin.json", R"({"structures": [{"file": "nothing.ply"}]})", "no such file"},
      {"color.twin.json", R"({"structures": [{"file": "k.ply", "color": [255, 0, 0]}]})", "outside 0-1"},
      {"opacity.twin.json", R"({"structures": [{"file": "k.ply", "opacity": 2}]})", "opacity"},
      {"units.twin.json", R"({"units": "inch", "structures": [{"file": "k.ply"}]})", "units"},
      {"dup.twin.json", R"({"structures": [{"file": "k.ply", "name": "a"}, {"file": "k.ply", "name": "a"}]})",
       "two structures"},
      {"pose.twin.json",
       R"({"structures": [{"file": "k.ply"}], "prototype_from_twin": {"R": [2,0,0,0,1,0,0,0,1], "t": [0,0,0]}})",
       "not a rotation"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    StatusOr<PatientTwin> twin = LoadTwin(Write(c.file, c.json));
    ASSERT_FALSE(twin.ok());
    EXPECT_NE(twin.status().message().find(c.expect), std::string::npos) << twin.status().message();
  }
}

TEST_F(TwinIoTest, JsonUnitsAndUnitsSuggestion) {
  // A 0.1 m kidney-sized box.
  ASSERT_TRUE(SavePly((dir_ / "k.ply").string(), MakeBox(Eigen::Vector3d(0.08, 0.05, 0.04))).ok());
  const std::string metres = Write("m.twin.json", R"({"units": "m", "structures": [{"file": "k.ply"}]})");
  StatusOr<PatientTwin> twin = LoadTwin(metres);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  EXPECT_NEAR(twin->Bounds().Size().x(), 80.0, 1e-3);

  // Without "units", the size looks like metres: a warning and a suggestion, applied only when asked.
  const std::string plain = Write("p.twin.json", R"({"structures": [{"file": "k.ply"}]})");
  TwinLoadReport report;
  twin = LoadTwin(plain, TwinLoadOptions(), &report);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  EXPECT_FALSE(report.units.plausible_mm);
  EXPECT_EQ(report.units.suggested_unit, "m");
  EXPECT_EQ(report.units.suggested_scale, 1000.0);
  EXPECT_FALSE(report.units_applied);
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings.back().find("scale by 1000"), std::string::npos) << report.warnings.back();
  EXPECT_NEAR(twin->Bounds().Size().x(), 0.08, 1e-6);
  TwinLoadOptions apply;
  apply.apply_units_suggestion = true;
  twin = LoadTwin(plain, apply, &report);
  ASSERT_TRUE(twin.ok());
  EXPECT_TRUE(report.units_applied);
  EXPECT_NEAR(twin->Bounds().Size().x(), 80.0, 1e-3);
}

TEST_F(TwinIoTest, FolderOfMeshesGuessesRolesFromFileNames) {
  const fs::path folder = dir_ / "case12";
  fs::create_directories(folder);
  ASSERT_TRUE(SavePly((folder / "Kidney_left.ply").string(), MakeEllipsoid({55, 30, 25}, 3)).ok());
  ASSERT_TRUE(SavePly((folder / "tumor.ply").string(), MakeUvSphere(10, 12, 6)).ok());
  ASSERT_TRUE(SavePly((folder / "renal_artery.ply").string(), MakeBox({40, 5, 5})).ok());
  ASSERT_TRUE(SavePly((folder / "renal vein.ply").string(), MakeBox({40, 6, 6})).ok());
  ASSERT_TRUE(SavePly((folder / "ureter.ply").string(), MakeBox({4, 4, 60})).ok());
  Write("case12/notes.txt", "not a mesh");
  TwinLoadReport report;
  StatusOr<PatientTwin> twin = LoadTwin(folder.string(), TwinLoadOptions(), &report);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  EXPECT_EQ(report.source_kind, "folder");
  EXPECT_EQ(twin->name, "case12");
  ASSERT_EQ(twin->structures.size(), 5u);
  auto role = [&](const std::string& name) {
    const int i = twin->FindName(name);
    EXPECT_GE(i, 0) << name;
    return i >= 0 ? twin->structures[i].role : StructureRole::kOther;
  };
  EXPECT_EQ(role("Kidney_left"), StructureRole::kParenchyma);
  EXPECT_EQ(role("tumor"), StructureRole::kTumour);
  EXPECT_EQ(role("renal_artery"), StructureRole::kArtery);
  EXPECT_EQ(role("renal vein"), StructureRole::kVein);
  EXPECT_EQ(role("ureter"), StructureRole::kUrinaryTract);

  // A single mesh file is a one-structure twin named after it.
  twin = LoadTwin((folder / "tumor.ply").string(), TwinLoadOptions(), &report);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  EXPECT_EQ(report.source_kind, "mesh");
  ASSERT_EQ(twin->structures.size(), 1u);
  EXPECT_EQ(twin->structures[0].role, StructureRole::kTumour);

  EXPECT_FALSE(LoadTwin((dir_ / "nothing").string()).ok());
  fs::create_directories(dir_ / "empty");
  StatusOr<PatientTwin> empty = LoadTwin((dir_ / "empty").string());
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("no mesh files"), std::string::npos);
}

TEST(TwinSharedDataTest, SciKitSurgeryLiverFolderAppliesColoursAndDefaults) {
  const fs::path liver = kData / "sks-liver-models";
  if (!fs::exists(liver)) GTEST_SKIP() << "shared test data not found: " << liver;
  TwinLoadReport report;
  StatusOr<PatientTwin> twin = LoadTwin(liver.string(), TwinLoadOptions(), &report);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  // Nine VTK structures plus liver.ply (renamed, as liver.vtk has the same stem); liver.vtp is skipped.
  EXPECT_EQ(twin->structures.size(), 10u);
  EXPECT_GE(report.warnings.size(), 2u);
  EXPECT_TRUE(report.units.plausible_mm) << report.units.message;
  auto get = [&](const std::string& name) -> const TwinStructure& {
    const int i = twin->FindName(name);
    EXPECT_GE(i, 0) << name;
    return twin->structures[std::max(i, 0)];
  };
  const TwinStructure& arteries = get("arteries");
  EXPECT_EQ(arteries.role, StructureRole::kArtery);
  EXPECT_TRUE(arteries.color.isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_FLOAT_EQ(arteries.opacity, 0.8f);  // patient_defaults.json
  const TwinStructure& portal = get("portal_vein");
  EXPECT_EQ(portal.role, StructureRole::kVein);
  EXPECT_TRUE(portal.color.isApprox(Eigen::Vector3f(1.0f, 0.333f, 1.0f), 1e-4f));  // colours.txt
  const TwinStructure& tumours = get("liver_tumours");
  EXPECT_EQ(tumours.role, StructureRole::kTumour);
  EXPECT_FLOAT_EQ(tumours.opacity, 0.8f);  // "liver_tumor" in patient_defaults.json
  EXPECT_TRUE(tumours.color.isApprox(Eigen::Vector3f(1, 1, 0)));
  EXPECT_FLOAT_EQ(get("liver").opacity, 0.6f);
  EXPECT_EQ(get("liver").role, StructureRole::kParenchyma);
  EXPECT_FLOAT_EQ(get("liver_cysts").opacity, 0.8f);
  EXPECT_EQ(get("hepatic_veins").role, StructureRole::kVein);
  size_t faces = 0;
  for (const TwinStructure& s : twin->structures) faces += s.mesh.NumFaces();
  EXPECT_EQ(faces, 20000u + 9980 + 14600 + 14028 + 2086 + 938 + 2930 + 4052 + 9408 + 4000);
}

TEST(TwinSharedDataTest, KidneyFolderAndPhantomFolder) {
  const fs::path kidney = kData / "sks-kidney-models";
  if (!fs::exists(kidney)) GTEST_SKIP() << "shared test data not found: " << kidney;
  TwinLoadReport report;
  StatusOr<PatientTwin> twin = LoadTwin(kidney.string(), TwinLoadOptions(), &report);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  ASSERT_EQ(twin->structures.size(), 3u);
  EXPECT_EQ(twin->structures[twin->FindName("kidney")].role, StructureRole::kParenchyma);
  EXPECT_EQ(twin->structures[twin->FindName("Tumor")].role, StructureRole::kTumour);
  EXPECT_EQ(twin->structures[twin->FindName("tumors")].role, StructureRole::kTumour);
  EXPECT_TRUE(report.units.plausible_mm) << report.units.message;

  const fs::path phantom = kData / "bard-liver-phantom-models";
  if (!fs::exists(phantom)) GTEST_SKIP() << "shared test data not found: " << phantom;
  twin = LoadTwin(phantom.string());
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  ASSERT_EQ(twin->structures.size(), 4u);
  const int veins = twin->FindName("1_hepatic veins_scaled");  // the file name has a space
  ASSERT_GE(veins, 0);
  EXPECT_EQ(twin->structures[veins].role, StructureRole::kVein);
  EXPECT_TRUE(twin->structures[veins].color.isApprox(Eigen::Vector3f(1, 0, 1)));  // colours.txt
  EXPECT_EQ(twin->structures[twin->FindName("2_lump_scale_50")].role, StructureRole::kTumour);
}

}  // namespace
}  // namespace twinlabel
