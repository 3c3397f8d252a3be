// Issue 20: real recordings from the first minute. `new --fov` (estimated pinhole camera), `calib set` (replace
// it, report overlay motion), `twin init` (guessed twin description with its doubtful guesses in --json) and the
// two-command onboarding on the real video and liver folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/calibration_io.h"
#include "assets/mesh_io.h"
#include "assets/pose_track.h"
#include "assets/twin_io.h"
#include "assets/video_writer.h"
#include "core/mesh_primitives.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

using testing::CliResult;

const fs::path kData = TWINLABEL_SHARED_DATA_DIR;

class OnboardFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    VideoWriterOptions options;
    options.fps = 25.0;
    auto writer = VideoWriter::Open(P("video.mp4"), kWidth, kHeight, options);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int i = 0; i < kFrames; ++i) {
      cv::Mat frame(kHeight, kWidth, CV_8UC3, cv::Scalar(40, 60, 90));
      cv::circle(frame, cv::Point(10 + 2 * i, 24), 6, cv::Scalar(200, 220, 240), -1);
      ASSERT_TRUE((*writer)->Write(frame).ok());
    }
    ASSERT_TRUE((*writer)->Close().ok());
    Calibration calib;
    calib.left = *CameraModel::FromK((Eigen::Matrix3d() << 60, 0, 31.5, 0, 60, 23.5, 0, 0, 1).finished(), kWidth,
                                     kHeight, {-0.05, 0.01, 0, 0, 0});
    ASSERT_TRUE(SaveCalibration(P("calib.yaml"), calib).ok());
    Calibration wrong;
    wrong.left = *CameraModel::FromK((Eigen::Matrix3d() << 60, 0, 25, 0, 60, 25, 0, 0, 1).finished(), 50, 50);
    ASSERT_TRUE(SaveCalibration(P("wrong.yaml"), wrong).ok());
    PatientTwin twin;
    twin.name = "test kidney";
    TwinStructure s;
    s.name = "parenchyma";
    s.role = StructureRole::kParenchyma;
    s.mesh = MakeBox(Eigen::Vector3d(40, 60, 30));
    twin.structures.push_back(s);
    auto json = SaveTwin(P("twin"), twin);
    ASSERT_TRUE(json.ok()) << json.status().message();
    twin_json_ = *json;
    PoseTrack track;
    track.camera = calib.left;
    track.fps = 25.0;
    for (int index : {0, 10, 19}) {
      PoseTrackFrame f;
      f.index = index;
      f.cam_from_twin = Rigid3::Exp((Vector6d() << 0.1, -0.05, 0.02, 3, -2, 200).finished());
      track.frames.push_back(f);
    }
    ASSERT_TRUE(WritePoseTrack(P("track.json"), track).ok());
  }

  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, dir_); }
  nlohmann::json RunJson(const std::string& args) const {
    const CliResult r = Run(args);
    EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not one JSON document on stdout for " << args << ": " << e.what() << "\n" << r.out;
      return nlohmann::json();
    }
  }
  std::string NewFov() const {
    return "new " + P("p.twinlabel") + " --video " + P("video.mp4") + " --fov 70 --twin " + twin_json_;
  }

  static constexpr int kWidth = 64, kHeight = 48, kFrames = 20;
  testing::TestDir scratch_{"onboard_cli"};
  const fs::path& dir_ = scratch_.path();
  std::string twin_json_;
};

using FovCliTest = OnboardFixture;
using CalibSetCliTest = OnboardFixture;
using TwinInitCliTest = OnboardFixture;

TEST_F(FovCliTest, NewWithFovStoresAnEstimatedPinhole) {
  const nlohmann::json created = RunJson(NewFov() + " --json");
  const double f = 32.0 / std::tan(35.0 * M_PI / 180.0);  // (W/2) / tan(fov/2) = 45.70 px
  EXPECT_NEAR(created["sequence"]["K"][0][0].get<double>(), f, 1e-9);
  EXPECT_EQ(created["sequence"]["intrinsics_estimated"], true);
  bool said = false;
  for (const auto& w : created["warnings"]) said = said || w.get<std::string>().find("estimated") != std::string::npos;
  EXPECT_TRUE(said) << created["warnings"].dump();

  const nlohmann::json info = RunJson("info " + P("p.twinlabel") + " --json");
  ASSERT_EQ(info["sequences"].size(), 1u);
  const nlohmann::json& seq = info["sequences"][0];
  EXPECT_NEAR(seq["K"][0][0].get<double>(), f, 1e-9);
  EXPECT_NEAR(seq["K"][1][1].get<double>(), f, 1e-9);
  EXPECT_DOUBLE_EQ(seq["K"][0][2].get<double>(), 31.5);
  EXPECT_DOUBLE_EQ(seq["K"][1][2].get<double>(), 23.5);
  EXPECT_EQ(seq["calibration"], "");
  for (const auto& d : seq["dist"]) EXPECT_EQ(d.get<double>(), 0.0);
  EXPECT_EQ(seq["intrinsics_estimated"], true);
  EXPECT_EQ(seq["intrinsics_source"], "estimated:fov=70");
  const CliResult text = Run("info " + P("p.twinlabel"));
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("estimated:fov=70"), std::string::npos) << text.out;
}

TEST_F(FovCliTest, CalibAndFovExcludeEachOtherAndOneIsNeeded) {
  CliResult both = Run(NewFov() + " --calib " + P("calib.yaml"));
  EXPECT_EQ(both.code, 2) << both.err;
  EXPECT_NE(both.err.find("--calib"), std::string::npos) << both.err;
  EXPECT_NE(both.err.find("--fov"), std::string::npos) << both.err;
  CliResult neither = Run("new " + P("p.twinlabel") + " --video " + P("video.mp4") + " --twin " + twin_json_);
  EXPECT_EQ(neither.code, 2) << neither.err;
  EXPECT_NE(neither.err.find("--calib"), std::string::npos) << neither.err;
  EXPECT_NE(neither.err.find("--fov"), std::string::npos) << neither.err;
  EXPECT_FALSE(fs::exists(P("p.twinlabel")));
  EXPECT_EQ(Run(NewFov() + " --right-video " + P("video.mp4")).code, 2);
  const CliResult none =
      Run("new " + P("p.twinlabel") + " --video " + P("video.mp4") + " --calib none --twin " + twin_json_);
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("--fov"), std::string::npos) << none.err;
}

TEST_F(CalibSetCliTest, ReplacesTheEstimateAndReportsOverlayMotion) {
  RunJson(NewFov() + " --json");
  RunJson("keyframes import " + P("p.twinlabel") + " --poses " + P("track.json") + " --json");
  const nlohmann::json set = RunJson("calib set " + P("p.twinlabel") + " --calib " + P("calib.yaml") + " --json");
  EXPECT_EQ(set["estimated_before"], true);
  EXPECT_EQ(set["intrinsics_estimated"], false);
  EXPECT_DOUBLE_EQ(set["after"]["K"][0][0].get<double>(), 60.0);
  ASSERT_EQ(set["keyframe_overlay_motion"].size(), 3u);
  for (const auto& m : set["keyframe_overlay_motion"]) {
    EXPECT_GT(m["points"].get<int>(), 0);
    EXPECT_GT(m["mean_px"].get<double>(), 0.1);  // fx 45.7 -> 60 with the same pose
    EXPECT_GE(m["max_px"].get<double>(), m["mean_px"].get<double>());
  }
  const nlohmann::json info = RunJson("info " + P("p.twinlabel") + " --json");
  const nlohmann::json& seq = info["sequences"][0];
  EXPECT_DOUBLE_EQ(seq["K"][0][0].get<double>(), 60.0);
  EXPECT_EQ(seq["calibration"], "calib.yaml");
  EXPECT_EQ(seq["intrinsics_estimated"], false);
  EXPECT_EQ(seq["intrinsics_source"], "calibration");
}

TEST_F(CalibSetCliTest, WrongSizeFailsAndChangesNothing) {
  RunJson(NewFov() + " --json");
  const nlohmann::json before = RunJson("info " + P("p.twinlabel") + " --json");
  const CliResult r = Run("calib set " + P("p.twinlabel") + " --calib " + P("wrong.yaml"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("50x50"), std::string::npos) << r.err;
  const nlohmann::json after = RunJson("info " + P("p.twinlabel") + " --json");
  EXPECT_EQ(after["sequences"][0]["K"], before["sequences"][0]["K"]);
  EXPECT_EQ(after["sequences"][0]["intrinsics_estimated"], true);
  EXPECT_EQ(Run("calib set " + P("p.twinlabel")).code, 2);  // --calib is required
}

TEST_F(TwinInitCliTest, MetresMeshIsReportedAndPathsAreRelative) {
  fs::create_directories(P("meshes"));
  TriangleMesh kidney = MakeBox(Eigen::Vector3d(40, 60, 30));
  TriangleMesh tumour = MakeBox(Eigen::Vector3d(0.02, 0.02, 0.02));  // metres
  ASSERT_TRUE(SavePly(P("meshes/kidney.ply"), kidney, true).ok());
  ASSERT_TRUE(SavePly(P("meshes/tumour.ply"), tumour, true).ok());
  const nlohmann::json doc = RunJson("twin init " + P("meshes") + " --out " + P("meshes/k.twin.json") + " --json");
  bool units = false;
  for (const auto& w : doc["warnings"]) {
    const std::string s = w.get<std::string>();
    units = units || (s.find("units") != std::string::npos && s.find("tumour") != std::string::npos &&
                      s.find("metres") != std::string::npos);
  }
  EXPECT_TRUE(units) << doc["warnings"].dump(1);
  EXPECT_EQ(doc["outside_paths"], false);
  // The written description loads as a twin, with paths relative to it and the guessed roles.
  const nlohmann::json written = nlohmann::json::parse(testing::SlurpFile(P("meshes/k.twin.json")));
  ASSERT_EQ(written["structures"].size(), 2u);
  EXPECT_EQ(written["structures"][0]["file"], "kidney.ply");
  EXPECT_EQ(written["structures"][0]["role"], "parenchyma");
  EXPECT_EQ(written["structures"][1]["role"], "tumour");
  EXPECT_TRUE(LoadTwin(P("meshes/k.twin.json")).ok());
  // Refuses to replace it without --force.
  EXPECT_EQ(Run("twin init " + P("meshes") + " --out " + P("meshes/k.twin.json")).code, 1);
  EXPECT_EQ(Run("twin init " + P("meshes") + " --out " + P("meshes/k.twin.json") + " --force --json").code, 0);
}

TEST_F(TwinInitCliTest, RealLiverFolderDoubtsAreInTheJson) {
  const fs::path liver = kData / "sks-liver-models";
  if (!fs::exists(liver)) GTEST_SKIP() << "shared test data not found: " << liver;
  const nlohmann::json doc = RunJson("twin init " + liver.string() + " --out " + P("liver.twin.json") + " --json");
  std::string duplicate, far;
  for (const auto& w : doc["warnings"]) {
    const std::string s = w.get<std::string>();
    if (s.rfind("duplicate role", 0) == 0) duplicate = s;
    if (s.rfind("far mesh", 0) == 0) far = s;
  }
  EXPECT_NE(duplicate.find("liver.ply"), std::string::npos) << doc["warnings"].dump(1);
  EXPECT_NE(duplicate.find("liver.vtk"), std::string::npos) << duplicate;
  EXPECT_NE(far.find("liver.ply"), std::string::npos) << doc["warnings"].dump(1);
  EXPECT_NE(far.find(" mm "), std::string::npos) << far;
  EXPECT_EQ(doc["outside_paths"], true);
  int parenchyma = 0;
  for (const auto& s : doc["structures"]) {
    if (s["role"] == "parenchyma") ++parenchyma;
    if (s["name"] == "liver_cysts") {
      EXPECT_EQ(s["role"], "other");
    }
    if (s["name"] == "liver_tumours") {
      EXPECT_EQ(s["role"], "tumour");
    }
    EXPECT_TRUE(fs::path(s["file"].get<std::string>()).is_absolute());
  }
  EXPECT_EQ(parenchyma, 1);
}

TEST(TwinInitRoleTest, PartsOfTheOrganAreNotItsParenchyma) {
  EXPECT_EQ(GuessStructureRole("liver"), StructureRole::kParenchyma);
  EXPECT_EQ(GuessStructureRole("Kidney_left"), StructureRole::kParenchyma);
  EXPECT_EQ(GuessStructureRole("0_small_liver_phantom_patch"), StructureRole::kParenchyma);
  EXPECT_EQ(GuessStructureRole("liver_cysts"), StructureRole::kOther);
  EXPECT_EQ(GuessStructureRole("kidney stones"), StructureRole::kOther);
  EXPECT_EQ(GuessStructureRole("liver_tumours"), StructureRole::kTumour);
  EXPECT_EQ(GuessStructureRole("hepatic_veins"), StructureRole::kVein);
}

TEST(OnboardRealDataTest, TwoCommandsFromTheRealVideoAndLiverFolder) {
  const fs::path liver = kData / "sks-liver-models", video = kData / "lap-video-rvim" / "endo.mp4";
  if (!fs::exists(liver) || !fs::exists(video)) GTEST_SKIP() << "shared test data not found: " << kData;
  testing::TestDir dir("onboard_real");
  const std::string twin = dir.File("liver.twin.json"), project = dir.File("p.twinlabel");
  const CliResult init = testing::RunTwinlabel("twin init " + liver.string() + " --out " + twin, dir.path());
  ASSERT_EQ(init.code, 0) << init.err;
  // The description names meshes elsewhere: refused without the option, and the message names it.
  const std::string create = "new " + project + " --video " + video.string() + " --fov 70 --twin " + twin;
  const CliResult refused = testing::RunTwinlabel(create, dir.path());
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("--allow-outside-paths"), std::string::npos) << refused.err;
  const CliResult created = testing::RunTwinlabel(create + " --allow-outside-paths --json", dir.path());
  ASSERT_EQ(created.code, 0) << created.err;
  const nlohmann::json doc = nlohmann::json::parse(created.out);
  EXPECT_EQ(doc["sequence"]["width"], 1280);
  EXPECT_NEAR(doc["sequence"]["K"][0][0].get<double>(), 640.0 / std::tan(35.0 * M_PI / 180.0), 1e-6);
  EXPECT_EQ(doc["sequence"]["intrinsics_estimated"], true);
  int parenchyma = 0;
  for (const auto& s : doc["twin"]["structures"]) parenchyma += s["role"] == "parenchyma" ? 1 : 0;
  EXPECT_EQ(parenchyma, 1);
  const CliResult info = testing::RunTwinlabel("info " + project + " --json", dir.path());
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["sequences"][0]["intrinsics_source"], "estimated:fov=70");
}

}  // namespace
}  // namespace twinlabel
