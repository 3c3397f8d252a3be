// twinlabel synth --observed-contours, contours add|list|delete and evaluate, end to end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include <array>
#include <cstdio>

#include "core/rigid3.h"
#include "labelling/project_store.h"
#include "labelling/sequence_context.h"
#include "tracking/registration_metrics.h"
#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::testing::CliResult;

class ContoursCli : public ::testing::Test {
 protected:
  CliResult Run(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, scratch_.path()); }
  twinlabel::testing::TestDir scratch_{"contours_cli"};
};

TEST_F(ContoursCli, SynthContoursEvaluateAndEdits) {
  const std::string dir = scratch_.File("scene");
  const CliResult synth = Run("synth --out " + dir + " --frames 12 --size 192x160 --keyframe-every 6 "
                              "--observed-contours --json");
  ASSERT_EQ(synth.code, 0) << synth.err;
  const nlohmann::json s = nlohmann::json::parse(synth.out);
  ASSERT_GE(s["observed_contours"].get<int>(), 2);  // the organ on frames 0 and 6, the tumour where in view
  const std::string project = (fs::path(dir) / "project.twinlabel").string();

  // At the true poses (the keyframes), the contour error is near zero.
  const CliResult eval = Run("evaluate " + project + " --source keyframes --json");
  ASSERT_EQ(eval.code, 0) << eval.err;
  const nlohmann::json e = nlohmann::json::parse(eval.out);
  ASSERT_EQ(e["sequences"].size(), 1u);
  const nlohmann::json& seq = e["sequences"][0];
  EXPECT_EQ(seq["frames"], 2);
  ASSERT_TRUE(seq["contour"].contains("parenchyma"));
  EXPECT_LE(seq["contour"]["parenchyma"]["mean_px"]["max"].get<double>(), 0.5);
  const CliResult text = Run("evaluate " + project + " --source keyframes");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("parenchyma"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("translation error"), std::string::npos) << text.out;

  // Add, list, delete.
  const CliResult add = Run("contours add " + project + " --frame 3 --structure parenchyma --points '10,10;50,12;30,40' "
                            "--author tester --json");
  ASSERT_EQ(add.code, 0) << add.err;
  const int64_t id = nlohmann::json::parse(add.out)["id"].get<int64_t>();
  const CliResult list = Run("contours list " + project + " --frame 3 --json");
  ASSERT_EQ(list.code, 0) << list.err;
  const nlohmann::json l = nlohmann::json::parse(list.out);
  ASSERT_EQ(l["contours"].size(), 1u);
  EXPECT_EQ(l["contours"][0]["author"], "tester");
  EXPECT_EQ(l["contours"][0]["points"].size(), 3u);
  EXPECT_EQ(Run("contours delete " + project + " --id " + std::to_string(id)).code, 0);
  EXPECT_EQ(nlohmann::json::parse(Run("contours list " + project + " --frame 3 --json").out)["contours"].size(), 0u);

  // Refusals: exit 1 with a message, or 2 for usage.
  const CliResult unknown = Run("contours add " + project + " --frame 3 --structure spleen --points '1,1;5,1;3,4'");
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("unknown structure 'spleen'"), std::string::npos) << unknown.err;
  const CliResult late = Run("contours add " + project + " --frame 99 --structure parenchyma --points '1,1;5,1;3,4'");
  EXPECT_EQ(late.code, 1);
  EXPECT_NE(late.err.find("beyond the end"), std::string::npos) << late.err;
  EXPECT_EQ(Run("contours add " + project + " --frame 3 --structure parenchyma --points '1,1;x'").code, 1);
  EXPECT_EQ(Run("contours add " + project + " --frame 3 --structure parenchyma").code, 2);
  EXPECT_EQ(Run("contours delete " + project + " --id 9999").code, 1);
  EXPECT_EQ(Run("evaluate " + project + " --source guesswork").code, 2);
  EXPECT_EQ(Run("synth --out " + scratch_.File("x") + " --frames 4 --observed-contours").code, 2);
}

}  // namespace

namespace {

TEST_F(ContoursCli, RegisterContoursMovesAnOffsetStartBackOntoTheObservedContours) {
  const std::string dir = scratch_.File("scene");
  ASSERT_EQ(Run("synth --out " + dir + " --frames 4 --size 256x192 --keyframe-every 3 --observed-contours").code, 0);
  const std::string project = (fs::path(dir) / "project.twinlabel").string();
  twinlabel::Rigid3 truth;
  {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    ASSERT_TRUE(store.ok());
    auto k = (*store)->GetKeyframe((*store)->FindSequence("")->id, 0);
    ASSERT_TRUE(k.ok() && k->has_value());
    truth = (*k)->cam_from_twin;
  }
  twinlabel::Rigid3 start = truth;
  start.translation += Eigen::Vector3d(3.0, -2.0, 0.0);
  const auto r = start.RotationRowMajor();
  const nlohmann::json init = {{"R", std::vector<double>(r.begin(), r.end())},
                               {"t", {start.translation.x(), start.translation.y(), start.translation.z()}}};
  const std::string init_path = scratch_.File("init.json");
  std::ofstream(init_path) << init.dump();
  const CliResult reg = Run("register contours " + project + " --frame 0 --init " + init_path + " --json");
  ASSERT_EQ(reg.code, 0) << reg.err;
  const nlohmann::json doc = nlohmann::json::parse(reg.out);
  EXPECT_GT(doc["contour_mean_px_before"].get<double>(), 2.0);
  EXPECT_LT(doc["contour_mean_px"].get<double>(), 0.5);
  const Eigen::Vector3d t(doc["t"][0].get<double>(), doc["t"][1].get<double>(), doc["t"][2].get<double>());
  EXPECT_LT((t - truth.translation).norm(), 1.0);
  EXPECT_EQ(Run("register contours " + project + " --frame 1").code, 1);  // no contour on frame 1
  EXPECT_EQ(Run("register contours " + project + " --frame 0 --structures spleen").code, 1);
}

}  // namespace

namespace {

// `register contours --edge-weight` on a `synth --contour-hidden 0.5 --contour-noise 0.5` project (half of each
// outline observed, clicked with noise), from 5 mm / 5 deg starts: the silhouette-to-edge term against the contours
// alone and against `register snap` on the same starts, by the mean vertex error at the keyframe's true pose.
TEST_F(ContoursCli, RegisterContoursEdgeWeightHelpsHalfHiddenContours) {
  const std::string dir = scratch_.File("hidden");
  ASSERT_EQ(Run("synth --out " + dir + " --frames 4 --size 320x256 --seed 5 --keyframe-every 3 --observed-contours "
                "--contour-hidden 0.5 --contour-noise 0.5")
                .code,
            0);
  const std::string project = (fs::path(dir) / "project.twinlabel").string();
  twinlabel::Rigid3 truth;
  twinlabel::TriangleMesh kidney;
  {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    ASSERT_TRUE(store.ok());
    auto sequence = (*store)->FindSequence("");
    ASSERT_TRUE(sequence.ok());
    auto k = (*store)->GetKeyframe(sequence->id, 0);
    ASSERT_TRUE(k.ok() && k->has_value());
    truth = (*k)->cam_from_twin;
    auto ctx = twinlabel::LoadSequenceContext(**store, *sequence, false);
    ASSERT_TRUE(ctx.ok()) << ctx.status().message();
    kidney = ctx->twin.structures[static_cast<size_t>(ctx->twin.FindRole(twinlabel::StructureRole::kParenchyma))].mesh;
  }
  auto pose_of = [](const nlohmann::json& doc) {
    std::array<double, 9> r;
    for (int i = 0; i < 9; ++i) r[static_cast<size_t>(i)] = doc["R"][static_cast<size_t>(i)].get<double>();
    return twinlabel::Rigid3::FromRowMajor(
        r, Eigen::Vector3d(doc["t"][0].get<double>(), doc["t"][1].get<double>(), doc["t"][2].get<double>()));
  };
  double sum_alone = 0, sum_edges = 0, sum_snap = 0;
  int n = 0;
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, -1, 0)}) {
    const twinlabel::Rigid3 start =
        truth * twinlabel::Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, axis.normalized())),
                                  5.0 * Eigen::Vector3d(axis.y(), axis.x(), 0).normalized());
    const auto r = start.RotationRowMajor();
    const nlohmann::json init = {{"R", std::vector<double>(r.begin(), r.end())},
                                 {"t", {start.translation.x(), start.translation.y(), start.translation.z()}}};
    const std::string init_path = scratch_.File("init" + std::to_string(n) + ".json");
    std::ofstream(init_path) << init.dump();
    const std::string common = project + " --frame 0 --init " + init_path + " --json";
    const CliResult alone = Run("register contours " + common);
    const CliResult edges = Run("register contours " + common + " --edge-weight 1");
    const CliResult snap = Run("register snap " + common);
    ASSERT_EQ(alone.code, 0) << alone.err;
    ASSERT_EQ(edges.code, 0) << edges.err;
    ASSERT_EQ(snap.code, 0) << snap.err;
    const nlohmann::json e = nlohmann::json::parse(edges.out);
    EXPECT_EQ(e["edge_weight"].get<double>(), 1.0);
    EXPECT_GT(e["edge_matched"].get<int>(), 0);
    EXPECT_LT(e["contour_mean_px"].get<double>(), e["contour_mean_px_before"].get<double>());
    EXPECT_FALSE(nlohmann::json::parse(alone.out).contains("edge_matched"));
    const double by_alone = twinlabel::MeanVertexError(kidney, pose_of(nlohmann::json::parse(alone.out)), truth);
    const double by_edges = twinlabel::MeanVertexError(kidney, pose_of(e), truth);
    const double by_snap = twinlabel::MeanVertexError(kidney, pose_of(nlohmann::json::parse(snap.out)), truth);
    std::printf("[ register contours, half hidden ] start %.2f mm -> contours %.2f mm, with edges %.2f mm, snap %.2f "
                "mm\n",
                twinlabel::MeanVertexError(kidney, start, truth), by_alone, by_edges, by_snap);
    sum_alone += by_alone;
    sum_edges += by_edges;
    sum_snap += by_snap;
    ++n;
  }
  EXPECT_LT(sum_edges, sum_alone);
  EXPECT_LT(sum_edges, sum_snap);
  EXPECT_LE(sum_edges / n, 1.5);  // the issue's goal
  EXPECT_EQ(Run("register contours " + project + " --frame 0 --edge-weight -1").code, 2);
}

}  // namespace
