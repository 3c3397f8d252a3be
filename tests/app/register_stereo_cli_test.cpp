#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/calibration_io.h"
#include "assets/mesh_io.h"
#include "assets/pose_track.h"
#include "assets/twin_io.h"
#include "tests/app/cli_test_util.h"
#include "tracking/registration_metrics.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::Rigid3;
using twinlabel::testing::CliResult;

class RegisterStereoCli : public ::testing::Test {
 protected:
  CliResult Run(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, scratch_.path()); }
  std::string File(const std::string& name) const { return scratch_.File(name); }

  // A stereo scene and an initial pose a few mm / degrees off the ground truth of `frame`.
  void MakeScene(int frame) {
    const CliResult s = Run("synth --out " + File("scene") + " --preset stereo --frames 12 --size 640x512 --seed 4");
    ASSERT_EQ(s.code, 0) << s.err;
    auto gt = twinlabel::ReadPoseTrack(File("scene/gt.json"));
    ASSERT_TRUE(gt.ok()) << gt.status().message();
    truth_ = gt->frames.at(static_cast<size_t>(frame)).cam_from_twin;
    const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized())),
                       Eigen::Vector3d(3, -2, 3));
    init_ = truth_ * delta;
    const auto R = init_.RotationRowMajor();
    nlohmann::json pose = {{"R", std::vector<double>(R.begin(), R.end())},
                           {"t", {init_.translation.x(), init_.translation.y(), init_.translation.z()}}};
    std::ofstream(File("init.json")) << pose.dump();
  }
  std::string SceneArgs(int frame) const {
    return "--left " + File("scene/video.mp4") + " --right " + File("scene/right.mp4") + " --frame " +
           std::to_string(frame) + " --calib " + File("scene/calib.yaml") + " --twin " + File("scene/twin/twin.json");
  }

  twinlabel::testing::TestDir scratch_{"register_stereo_cli"};
  Rigid3 truth_, init_;
};

TEST_F(RegisterStereoCli, RegistersTheSyntheticVideoPairFromAnOffsetPose) {
  const int frame = 6;
  MakeScene(frame);
  const CliResult r =
      Run("register stereo " + SceneArgs(frame) + " --init " + File("init.json") + " --out " + File("cloud.ply") +
          " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  std::array<double, 9> R{};
  for (int i = 0; i < 9; ++i) R[static_cast<size_t>(i)] = doc["R"][static_cast<size_t>(i)].get<double>();
  const Rigid3 pose = Rigid3::FromRowMajor(R, Eigen::Vector3d(doc["t"][0], doc["t"][1], doc["t"][2]));
  auto twin = twinlabel::LoadTwin(File("scene/twin/twin.json"));
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  const auto& kidney = twin->structures.at(static_cast<size_t>(twin->FindRole(twinlabel::StructureRole::kParenchyma))).mesh;
  const double before = twinlabel::MeanVertexError(kidney, init_, truth_);
  const double after = twinlabel::MeanVertexError(kidney, pose, truth_);
  std::printf("[ register stereo cli ] %d points, mean vertex error %.2f -> %.2f mm, translation %.2f mm, rmse %.2f mm\n",
              doc["points"].get<int>(), before, after, twinlabel::TranslationDistance(pose, truth_),
              doc["rmse"].get<double>());
  EXPECT_GT(before, 3.0);
  EXPECT_LT(after, 2.0);
  EXPECT_LT(twinlabel::TranslationDistance(pose, truth_), 2.0);
  EXPECT_LT(doc["rmse"].get<double>(), doc["rmse_before"].get<double>());
  EXPECT_NEAR(doc["baseline_mm"].get<double>(), 4.5, 1e-6);
  EXPECT_EQ(doc["cam_from_twin"]["t"], doc["t"]);
  // The cloud file holds the reported points, at the scene's depths (150-250 mm).
  auto cloud = twinlabel::LoadPointCloud(File("cloud.ply"));
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  EXPECT_EQ(cloud->positions.size(), doc["points"].get<size_t>());
  EXPECT_GT(doc["depth_mm"]["median"].get<double>(), 120.0);
  EXPECT_LT(doc["depth_mm"]["median"].get<double>(), 280.0);
}

TEST_F(RegisterStereoCli, RefusesMonoCalibrationsBadFramesAndMissingOptions) {
  MakeScene(2);
  auto calibration = twinlabel::LoadCalibration(File("scene/calib.yaml"));
  ASSERT_TRUE(calibration.ok());
  twinlabel::Calibration mono;
  mono.left = calibration->left;
  ASSERT_TRUE(twinlabel::SaveCalibration(File("mono.yaml"), mono).ok());
  const std::string pair = "--left " + File("scene/video.mp4") + " --right " + File("scene/right.mp4");
  const std::string twin = " --twin " + File("scene/twin/twin.json") + " --init " + File("init.json");
  CliResult r = Run("register stereo " + pair + " --calib " + File("mono.yaml") + twin);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("mono"), std::string::npos) << r.err;
  r = Run("register stereo " + pair + " --frame 99 --calib " + File("scene/calib.yaml") + twin);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("outside"), std::string::npos) << r.err;
  r = Run("register stereo " + pair + " --calib " + File("scene/calib.yaml") + " --twin " + File("scene/twin/twin.json"));
  EXPECT_EQ(r.code, 2);  // --init is required
  r = Run("register stereo " + pair + " --layout diagonal --calib " + File("scene/calib.yaml") + twin);
  EXPECT_EQ(r.code, 1);
}

}  // namespace
