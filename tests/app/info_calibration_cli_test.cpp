// End-to-end test of `twinlabel info CALIB --json` on our YAML, a scikit-surgery set and a bad file.
#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "assets/calibration_io.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

using Result = testing::CliResult;

class InfoCalibrationCli : public ::testing::Test {
 protected:
  Result Run(const std::string& args) const { return testing::RunTwinlabel(args, dir_); }

  testing::TestDir scratch_{"info_calib"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(InfoCalibrationCli, StereoYamlJson) {
  Calibration c;
  Eigen::Matrix3d K;
  K << 1000, 0, 959.5, 0, 1001, 539.5, 0, 0, 1;
  c.left = *CameraModel::FromK(K, 1920, 1080, {-0.2, 0.05, 0, 0, 0});
  c.right = *CameraModel::FromK(K, 1920, 1080, {-0.21, 0.06, 0, 0, 0});
  c.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-3.0, 0.0, 4.0));
  const fs::path path = dir_ / "calib.yaml";
  ASSERT_TRUE(SaveCalibration(path.string(), c).ok());
  const Result r = Run("info " + path.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["kind"], "calibration");
  EXPECT_EQ(doc["format"], "opencv");
  EXPECT_TRUE(doc["stereo"].get<bool>());
  EXPECT_EQ(doc["left"]["width"], 1920);
  EXPECT_DOUBLE_EQ(doc["left"]["K"][1][1].get<double>(), 1001.0);
  EXPECT_EQ(doc["left"]["distortion"].size(), 5u);
  EXPECT_DOUBLE_EQ(doc["baseline_mm"].get<double>(), 5.0);
}

TEST_F(InfoCalibrationCli, ScikitSurgeryFileWithoutSizeAndBadFile) {
  std::ofstream(dir_ / "calib.left.intrinsic.txt") << "800 0 320\n0 800 240\n0 0 1\n";
  std::ofstream(dir_ / "calib.left.distortion.txt") << "-0.1 0.01 0 0\n";
  const Result r = Run("info " + (dir_ / "calib.left.intrinsic.txt").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["format"], "scikit-surgery");
  EXPECT_FALSE(doc["stereo"].get<bool>());
  EXPECT_TRUE(doc["left"]["width"].is_null());
  EXPECT_TRUE(doc.contains("size_note"));

  std::ofstream(dir_ / "junk.yaml") << "%YAML:1.0\nsomething: 3\n";
  const Result bad = Run("info " + (dir_ / "junk.yaml").string() + " --json");
  EXPECT_EQ(bad.code, 1);
  EXPECT_TRUE(bad.out.empty());
  EXPECT_NE(bad.err.find("something"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace twinlabel
