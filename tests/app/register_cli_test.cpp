// `twinlabel register icp|global|landmarks` end to end on files the test writes itself.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "assets/synth_kidney.h"
#include "core/rigid3.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::Rigid3;

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun RunCli(const std::string& args) {
  const std::string cmd = std::string(TWINLABEL_EXE) + " " + args + " 2>/dev/null";
  CliRun run;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

class RegisterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("twinlabel_register_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string WriteXyz(const std::string& name, const std::vector<Eigen::Vector3d>& pts) {
    std::string text;
    char line[128];
    for (const auto& p : pts) {
      std::snprintf(line, sizeof(line), "%.6f %.6f %.6f\n", p.x(), p.y(), p.z());
      text += line;
    }
    return Write(name, text);
  }
  fs::path dir_;
};

Rigid3 PoseFrom(const nlohmann::json& doc) {
  std::array<double, 9> r{};
  for (int i = 0; i < 9; ++i) r[i] = doc.at("R").at(i).get<double>();
  const auto& t = doc.at("t");
  return Rigid3::FromRowMajor(r, Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()));
}

const Rigid3 kTruth(Eigen::Quaterniond(Eigen::AngleAxisd(2.3, Eigen::Vector3d(0.3, -1, 0.6).normalized())),
                    Eigen::Vector3d(30, -12, 55));

TEST_F(RegisterCli, GlobalRecoversAPoseFarFromIdentity) {
  const twinlabel::TriangleMesh kidney = twinlabel::MakePrototypeKidney().structures.at(0).mesh;
  const auto target = kidney.SamplePoints(6000, 1);
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : kidney.SamplePoints(6000, 2))
    if (p.z() < 3) source.push_back(kTruth.Inverse() * p);  // the anterior part, moved
  const std::string src = WriteXyz("source.xyz", source), dst = WriteXyz("target.xyz", target);
  const CliRun run = RunCli("register global " + src + " " + dst + " --json --seed 3");
  ASSERT_EQ(run.code, 0) << run.out;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  const Rigid3 pose = PoseFrom(doc);
  EXPECT_LT(twinlabel::RotationDistance(pose, kTruth) * 180 / M_PI, 2.0);
  EXPECT_LT(twinlabel::TranslationDistance(pose, kTruth), 2.0);
  EXPECT_GT(doc.at("fitness").get<double>(), 0.95);
  EXPECT_LT(doc.at("rmse").get<double>(), 2.0);
  EXPECT_GT(doc.at("time_ms").get<double>(), 0.0);
  EXPECT_TRUE(doc.at("timing_ms").contains("ransac"));
  EXPECT_GT(doc.at("voxel_mm").get<double>(), 0.0);
  // Deterministic for a seed; an explicit voxel is used as given.
  const CliRun again = RunCli("register global " + src + " " + dst + " --json --seed 3");
  ASSERT_EQ(again.code, 0);
  EXPECT_EQ(nlohmann::json::parse(again.out).at("R"), doc.at("R"));
  const CliRun voxel = RunCli("register global " + src + " " + dst + " --json --voxel 4");
  ASSERT_EQ(voxel.code, 0) << voxel.out;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(voxel.out).at("voxel_mm").get<double>(), 4.0);
}

TEST_F(RegisterCli, GlobalAndIcpErrors) {
  EXPECT_EQ(RunCli("register global " + (dir_ / "missing.xyz").string() + " " + (dir_ / "m2.xyz").string()).code, 1);
  EXPECT_EQ(RunCli("register global").code, 2);
  const std::string tiny = WriteXyz("tiny.xyz", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  EXPECT_EQ(RunCli("register global " + tiny + " " + tiny + " --json").code, 1);
  EXPECT_EQ(RunCli("register global " + tiny + " " + tiny + " --voxel=-2").code, 1);
  // register icp keeps its output after the shared printing helper.
  const auto pts = twinlabel::MakePrototypeKidney().structures.at(0).mesh.SamplePoints(1500, 4);
  const std::string same = WriteXyz("same.xyz", pts);
  const CliRun icp = RunCli("register icp " + same + " " + same + " --json");
  ASSERT_EQ(icp.code, 0) << icp.out;
  const nlohmann::json doc = nlohmann::json::parse(icp.out);
  EXPECT_TRUE(PoseFrom(doc).IsApprox(Rigid3::Identity(), 1e-6, 1e-6));
  for (const char* key : {"rmse", "fitness", "iterations", "converged"}) EXPECT_TRUE(doc.contains(key)) << key;
}

TEST_F(RegisterCli, Landmarks3dAreExactAndReportResiduals) {
  const std::vector<Eigen::Vector3d> source = {{0, 0, 0}, {50, 0, 0}, {0, 40, 0}, {10, 10, 30}, {-20, 5, 12}};
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& s : source) {
    const Eigen::Vector3d t = kTruth * s;
    pairs.push_back({{"source", {s.x(), s.y(), s.z()}}, {"target", {t.x(), t.y(), t.z()}}});
  }
  const std::string file = Write("pairs3d.json", nlohmann::json{{"pairs3d", pairs}}.dump(1, ' ', false));
  const CliRun run = RunCli("register landmarks --pairs " + file + " --json");
  ASSERT_EQ(run.code, 0) << run.out;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  EXPECT_TRUE(PoseFrom(doc).IsApprox(kTruth, 1e-9, 1e-9));
  EXPECT_LT(doc.at("fre").get<double>(), 1e-9);
  EXPECT_LT(doc.at("rmsd").get<double>(), 1e-9);
  ASSERT_EQ(doc.at("residuals").size(), source.size());
  EXPECT_EQ(doc.at("pairs"), 5);
  EXPECT_EQ(doc.at("units"), "mm");
  // People get "key: value" lines.
  const CliRun human = RunCli("register landmarks --pairs " + file);
  ASSERT_EQ(human.code, 0);
  EXPECT_NE(human.out.find("fre: "), std::string::npos) << human.out;
  // A shifted landmark shows up in its residual.
  pairs[3]["target"][0] = pairs[3]["target"][0].get<double>() + 5.0;
  const std::string off = Write("off.json", nlohmann::json{{"pairs3d", pairs}}.dump());
  const CliRun moved = RunCli("register landmarks --pairs " + off + " --json");
  ASSERT_EQ(moved.code, 0);
  const nlohmann::json m = nlohmann::json::parse(moved.out);
  EXPECT_GT(m.at("fre").get<double>(), 1.0);
  const auto& res = m.at("residuals");
  EXPECT_EQ(std::max_element(res.begin(), res.end()) - res.begin(), 3);
}

TEST_F(RegisterCli, Landmarks2dByPnp) {
  Eigen::Matrix3d K;
  K << 700, 0, 320, 0, 700, 240, 0, 0, 1;
  const Rigid3 cam_from_model(kTruth.rotation, Eigen::Vector3d(5, -3, 200));
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0},  {40, 0, 5},  {0, 30, -10},
                                               {20, 20, 20}, {-25, 10, 0}, {10, -30, 15}};
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : points) {
    const Eigen::Vector3d c = cam_from_model * p;
    pairs.push_back({{"pixel", {K(0, 0) * c.x() / c.z() + K(0, 2), K(1, 1) * c.y() / c.z() + K(1, 2)}},
                     {"point", {p.x(), p.y(), p.z()}}});
  }
  const nlohmann::json k_rows = {{700, 0, 320}, {0, 700, 240}, {0, 0, 1}};
  const std::string file = Write("pairs2d.json", nlohmann::json{{"pairs2d", pairs}, {"K", k_rows}}.dump());
  const CliRun run = RunCli("register landmarks --pairs " + file + " --json");
  ASSERT_EQ(run.code, 0) << run.out;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  EXPECT_TRUE(PoseFrom(doc).IsApprox(cam_from_model, 1e-9, 1e-9));
  EXPECT_LT(doc.at("rmsd").get<double>(), 1e-8);
  EXPECT_EQ(doc.at("residuals").size(), points.size());
  EXPECT_EQ(doc.at("units"), "px");
  const std::string flat_k = Write("flat.json", nlohmann::json{{"pairs2d", pairs},
                                                               {"K", {700, 0, 320, 0, 700, 240, 0, 0, 1}}}.dump());
  EXPECT_EQ(RunCli("register landmarks --pairs " + flat_k + " --json").code, 0);
  const std::string no_k = Write("nok.json", nlohmann::json{{"pairs2d", pairs}}.dump());
  EXPECT_EQ(RunCli("register landmarks --pairs " + no_k).code, 1);
}

TEST_F(RegisterCli, LandmarkErrors) {
  EXPECT_EQ(RunCli("register landmarks --json").code, 2);  // --pairs is required
  EXPECT_EQ(RunCli("register landmarks --pairs " + (dir_ / "missing.json").string()).code, 1);
  EXPECT_EQ(RunCli("register landmarks --pairs " + Write("bad.json", "{not json")).code, 1);
  const std::string two = Write("two.json", R"({"pairs3d": [{"source": [0,0,0], "target": [1,0,0]},
                                                           {"source": [1,0,0], "target": [2,0,0]}]})");
  EXPECT_EQ(RunCli("register landmarks --pairs " + two).code, 1);
  const std::string line = Write("line.json", R"({"pairs3d": [{"source": [0,0,0], "target": [0,0,0]},
      {"source": [1,1,1], "target": [1,1,1]}, {"source": [2,2,2], "target": [2,2,2]}]})");
  EXPECT_EQ(RunCli("register landmarks --pairs " + line).code, 1);
  const std::string both = Write("both.json", R"({"pairs3d": [], "pairs2d": []})");
  EXPECT_EQ(RunCli("register landmarks --pairs " + both).code, 1);
  const std::string short_vec = Write("short.json", R"({"pairs3d": [{"source": [0,0], "target": [0,0,0]}]})");
  EXPECT_EQ(RunCli("register landmarks --pairs " + short_vec).code, 1);
}

}  // namespace
