// End-to-end test of `twinlabel info CALIB --json` on our YAML, a scikit-surgery set and a bad file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "assets/calibration_io.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class InfoCalibrationCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("twinlabel_info_calib_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result Run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = std::string(TWINLABEL_EXE) + " " + args + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  }

  fs::path dir_;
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
