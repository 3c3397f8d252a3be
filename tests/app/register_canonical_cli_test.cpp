// `twinlabel register canonical|align` end to end on meshes the test writes itself.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "core/rigid3.h"
#include "labelling/project_store.h"

namespace {

using twinlabel::Rigid3;
using twinlabel::testing::RunTwinlabel;
using twinlabel::testing::TestDir;

Rigid3 PoseOf(const nlohmann::json& j) {
  std::array<double, 9> r{};
  for (size_t i = 0; i < 9; ++i) r[i] = j.at("R").at(i).get<double>();
  return Rigid3::FromRowMajor(r, Eigen::Vector3d(j.at("t")[0].get<double>(), j.at("t")[1].get<double>(),
                                                 j.at("t")[2].get<double>()));
}

TEST(RegisterCanonicalCli, RecoversAMovedPrototypeAndWritesTheResidualPly) {
  TestDir dir("register_canonical");
  const twinlabel::PatientTwin proto = twinlabel::MakePrototypeKidney();
  twinlabel::TriangleMesh mesh = proto.structures[0].mesh;
  const Rigid3 twin_from_prototype(Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 2, -1).normalized())),
                                   Eigen::Vector3d(20, -40, 150));
  for (auto& p : mesh.positions) p = (twin_from_prototype * p.cast<double>()).cast<float>();
  mesh.normals.clear();
  ASSERT_TRUE(twinlabel::SavePly(dir.File("twin.ply"), mesh).ok());
  const auto r = RunTwinlabel("register canonical '" + dir.File("twin.ply") + "' --residual-ply '" +
                                  dir.File("residual.ply") + "' --out '" + dir.File("result.json") + "' --json",
                              dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  const Rigid3 est = PoseOf(doc.at("prototype_from_twin"));
  const double deg = twinlabel::RotationDistance(est, twin_from_prototype.Inverse()) * 180 / M_PI;
  const double mm = twinlabel::TranslationDistance(est, twin_from_prototype.Inverse());
  std::printf("[ figures ] register canonical CLI: %.3f deg, %.3f mm, rms non-rigid %.2f -> %.2f mm, %.0f ms\n", deg, mm,
              doc.at("rms_before_nonrigid").get<double>(), doc.at("rms_after_nonrigid").get<double>(),
              doc.at("time_ms").get<double>());
  EXPECT_LT(deg, 1.0);
  EXPECT_LT(mm, 1.0);
  EXPECT_TRUE(doc.contains("iterations"));
  EXPECT_TRUE(std::filesystem::exists(dir.File("result.json")));
  auto ply = twinlabel::LoadMesh(dir.File("residual.ply"));
  ASSERT_TRUE(ply.ok()) << ply.status().message();
  EXPECT_EQ(ply->NumVertices(), mesh.NumVertices());

  const auto missing = RunTwinlabel("register canonical '" + dir.File("none.ply") + "'", dir.path());
  EXPECT_EQ(missing.code, 1);
}

// --project stores prototype_from_twin in the twin's record (exports use it); mistakes write nothing.
TEST(RegisterCanonicalCli, ProjectOptionStoresTheRegistrationInTheTwinsRecord) {
  TestDir dir("register_canonical_project");
  const auto synth = RunTwinlabel("synth --out '" + dir.File("p") + "' --frames 4 --size 128x96 --keyframe-every 3",
                                  dir.path());
  ASSERT_EQ(synth.code, 0) << synth.err;
  const std::string project = dir.File("p/project.twinlabel");
  auto stored = [&]() {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    EXPECT_TRUE(store.ok());
    auto twins = (*store)->ListTwins();
    EXPECT_TRUE(twins.ok() && twins->size() == 1u);
    return twins->front().prototype_from_twin;
  };
  // synth's twin is built in the prototype's frame and says so (identity); a mistake must leave that as it is.
  const auto initial = stored();
  auto unchanged = [&]() {
    const auto now = stored();
    return now.has_value() == initial.has_value() && (!now || now->IsApprox(*initial, 0, 0));
  };

  // Refused before any work: another twin's path, an unknown id, --mirror.
  const auto wrong = RunTwinlabel("register canonical '" + dir.File("p/twin/twin.json") + "x' --project '" + project +
                                      "'", dir.path());
  EXPECT_EQ(wrong.code, 1);
  const auto wrong_path = RunTwinlabel("register canonical '" + dir.File("p/calib.yaml") + "' --project '" + project +
                                           "'", dir.path());
  EXPECT_EQ(wrong_path.code, 1);
  EXPECT_NE(wrong_path.err.find("--twin-id"), std::string::npos) << wrong_path.err;
  const auto mirrored = RunTwinlabel("register canonical '" + dir.File("p/twin") + "' --mirror --project '" + project +
                                         "'", dir.path());
  EXPECT_EQ(mirrored.code, 1);
  EXPECT_NE(mirrored.err.find("--prototype"), std::string::npos) << mirrored.err;
  EXPECT_TRUE(unchanged());

  const auto r = RunTwinlabel("register canonical '" + dir.File("p/twin") + "' --project '" + project + "' --json",
                              dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc.at("stored_in_project").get<std::string>(), project);
  const auto kept = stored();
  ASSERT_TRUE(kept.has_value());
  EXPECT_TRUE(kept->IsApprox(PoseOf(doc.at("prototype_from_twin")), 1e-9, 1e-6));
  EXPECT_FALSE(unchanged());  // the registration's own estimate, not synth's exact identity
}

TEST(RegisterCanonicalCli, AlignPrintsTargetFromSource) {
  TestDir dir("register_align");
  const twinlabel::PatientTwin proto = twinlabel::MakePrototypeKidney();
  twinlabel::TriangleMesh src = proto.structures[0].mesh, dst = src;
  const Rigid3 truth(Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d(0, 1, 1).normalized())),
                     Eigen::Vector3d(-5, 30, 80));
  for (auto& p : dst.positions) p = (truth * p.cast<double>()).cast<float>();
  src.normals.clear();
  dst.normals.clear();
  ASSERT_TRUE(twinlabel::SavePly(dir.File("src.ply"), src).ok());
  ASSERT_TRUE(twinlabel::SavePly(dir.File("dst.ply"), dst).ok());
  const auto r = RunTwinlabel("register align '" + dir.File("src.ply") + "' '" + dir.File("dst.ply") + "' --json",
                              dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  const Rigid3 est = PoseOf(doc);
  EXPECT_LT(twinlabel::RotationDistance(est, truth) * 180 / M_PI, 0.5);
  EXPECT_LT(twinlabel::TranslationDistance(est, truth), 0.5);
  EXPECT_TRUE(doc.contains("rmse"));
  EXPECT_EQ(RunTwinlabel("register align '" + dir.File("src.ply") + "'", dir.path()).code, 2);
}

}  // namespace
