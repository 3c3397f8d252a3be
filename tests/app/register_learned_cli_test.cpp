// `twinlabel register learned` end to end: a small synthetic scene (a patient seed the shipped model never saw),
// poses from the shipped model of tools/train/model/, compared with the scene's ground-truth keyframes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/bop_format.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

using testing::RunTwinlabel;
using testing::TestDir;

const std::string kModel = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.onnx";

TEST(RegisterLearnedCli, PredictsPosesNearTheLabelsAndWritesThem) {
  TestDir dir("register_learned");
  const std::string scene = dir.File("scene");
  auto synth = RunTwinlabel("synth --out '" + scene + "' --preset fast --frames 61 --size 192x160 --seed 505 "
                            "--keyframe-every 10 --observed-contours --threads 1",
                            dir.path());
  ASSERT_EQ(synth.code, 0) << synth.err;
  const std::string project = "'" + scene + "/project.twinlabel'";
  auto r = RunTwinlabel("register learned " + project + " --model '" + kModel + "' --frames 0,20,40,60 --json",
                        dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc.at("count").get<int>(), 4);
  EXPECT_FALSE(doc.at("written").get<bool>());
  for (const auto& f : doc.at("frames")) {
    Eigen::Matrix3d R;
    for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = f.at("R")[static_cast<size_t>(i)].get<double>();
    EXPECT_TRUE(R.isUnitary(1e-9));
    EXPECT_GT(f.at("t")[2].get<double>(), 50.0);  // in front of the camera, at a plausible depth
    ASSERT_TRUE(f.contains("vertex_error_mm"));   // every listed frame is a GT keyframe
  }
  // A loose bound: the mean-pose baseline on these scenes is about 30-40 mm (see tools/train/README.md).
  EXPECT_LT(doc.at("mean_vertex_error_mm").get<double>(), 25.0);
  // The keyframes carry observed contours: each prediction's contour alignment error is reported.
  ASSERT_TRUE(doc.contains("mean_contour_error_px")) << r.out;
  EXPECT_GT(doc.at("contours_measured").get<int>(), 3);
  EXPECT_GT(doc.at("mean_contour_error_px").get<double>(), 0.0);
  EXPECT_TRUE(doc.at("frames")[0].contains("contour_error"));

  auto w = RunTwinlabel("register learned " + project + " --model '" + kModel + "' --frames 5,15 --write --json",
                        dir.path());
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_TRUE(nlohmann::json::parse(w.out).at("written").get<bool>());
  auto info = RunTwinlabel("info " + project + " --json", dir.path());
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("registered_learned"), std::string::npos) << info.out;
}

TEST(RegisterLearnedCli, BopCsvParsesBackAndMatchesThePredictions) {
  TestDir dir("register_learned_bop");
  const std::string scene = dir.File("scene");
  ASSERT_EQ(RunTwinlabel("synth --out '" + scene + "' --frames 21 --size 192x160 --seed 506 --keyframe-every 10 "
                         "--threads 1", dir.path()).code, 0);
  const std::string project = "'" + scene + "/project.twinlabel'";
  const std::string csv = dir.File("preds.csv");
  auto r = RunTwinlabel("register learned " + project + " --model '" + kModel + "' --frames 0,7,20 --bop-csv '" +
                        csv + "' --json", dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc.at("bop_csv").get<std::string>(), csv);
  auto rows = ReadBop19Csv(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 3u);
  for (size_t i = 0; i < rows->size(); ++i) {
    const Bop19Result& row = (*rows)[i];
    const nlohmann::json& f = doc.at("frames")[i];
    EXPECT_EQ(row.scene_id, 1);  // the sequence id, as `export --format bop` names its scene folder
    EXPECT_EQ(row.im_id, f.at("index").get<int>());
    EXPECT_EQ(row.obj_id, 1);
    EXPECT_DOUBLE_EQ(row.score, 1.0);
    const Eigen::Matrix3d R = row.cam_from_model.rotation.toRotationMatrix();
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(R(k / 3, k % 3), f.at("R")[static_cast<size_t>(k)].get<double>(), 1e-9);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(row.cam_from_model.translation[k], f.at("t")[static_cast<size_t>(k)].get<double>(), 1e-9);
    EXPECT_NEAR(row.time_s, f.at("ms").get<double>() / 1000.0, 1e-9);
    EXPECT_GT(row.time_s, 0.0);
  }
  EXPECT_EQ((*rows)[1].im_id, 7);
  // An unwritable path fails the command (exit 1) with the path in the message.
  auto bad = RunTwinlabel("register learned " + project + " --model '" + kModel + "' --frames 0 --bop-csv '" +
                          dir.File("no/such/dir/p.csv") + "'", dir.path());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("p.csv"), std::string::npos) << bad.err;
}

TEST(RegisterLearnedCli, BadModelOrFramesFail) {
  TestDir dir("register_learned_bad");
  const std::string scene = dir.File("scene");
  ASSERT_EQ(RunTwinlabel("synth --out '" + scene + "' --frames 3 --size 192x160 --keyframe-every 1 --threads 1",
                         dir.path()).code, 0);
  const std::string project = "'" + scene + "/project.twinlabel'";
  auto missing = RunTwinlabel("register learned " + project + " --model '" + dir.File("none.onnx") + "'", dir.path());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("does not exist"), std::string::npos) << missing.err;
  auto frames = RunTwinlabel("register learned " + project + " --model '" + kModel + "' --frames 0,9", dir.path());
  EXPECT_EQ(frames.code, 1);
  EXPECT_NE(frames.err.find("beyond the sequence"), std::string::npos) << frames.err;
  auto usage = RunTwinlabel("register learned " + project, dir.path());
  EXPECT_EQ(usage.code, 2);
  // The shipped model predicts cam_from_prototype. synth's twin carries prototype_from_twin; the same scene added
  // with a bare mesh as its twin does not: refused, naming the registration that provides it, unless the twin's
  // frame is declared to be the prototype's.
  const std::string bare = "'" + dir.File("bare.twinlabel") + "'";
  auto added = RunTwinlabel("new " + bare + " --video '" + scene + "/video.mp4' --calib '" + scene +
                            "/calib.yaml' --twin '" + scene + "/twin/parenchyma.ply'", dir.path());
  ASSERT_EQ(added.code, 0) << added.err;
  auto no_prototype = RunTwinlabel("register learned " + bare + " --model '" + kModel + "' --frames 0", dir.path());
  EXPECT_EQ(no_prototype.code, 1);
  EXPECT_NE(no_prototype.err.find("twinlabel register canonical"), std::string::npos) << no_prototype.err;
  EXPECT_NE(no_prototype.err.find("--project"), std::string::npos) << no_prototype.err;
  EXPECT_NE(no_prototype.err.find("--assume-prototype-frame"), std::string::npos) << no_prototype.err;
  EXPECT_TRUE(no_prototype.out.empty()) << no_prototype.out;
  auto assumed = RunTwinlabel("register learned " + bare + " --model '" + kModel +
                              "' --assume-prototype-frame --frames 0 --json", dir.path());
  EXPECT_EQ(assumed.code, 0) << assumed.err;
}

}  // namespace
}  // namespace twinlabel
