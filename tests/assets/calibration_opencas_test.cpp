#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "assets/calibration_formats.h"
#include "assets/calibration_io.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string WriteText(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / ("twinlabel_opencas_" + name);
  std::ofstream(path) << text;
  return path.string();
}

const char* kTwoCameras =
    "RAT\n2\n"
    " 640 480 500 0 320 0 510 240 0 0 1  -0.1 0.05 0.001 -0.002 0.01 0.2 0.03 0.04  1 0 0 0 1 0 0 0 1  0 0 0\n"
    " 640 480 505 0 330 0 515 250 0 0 1  -0.2 0.06 0.002 -0.001 0.02 0.1 0.02 0.03  1 0 0 0 1 0 0 0 1  -4.5 0.1 0.2\n"
    " 0.9 0 -30 0 1 -1 0 0 1\n";

TEST(OpenCasCalibration, ReadsBothCamerasWithTheRationalModel) {
  const std::string path = WriteText("two.txt", kTwoCameras);
  auto format = DetectCalibrationFormat(path);
  ASSERT_TRUE(format.ok()) << format.status().message();
  EXPECT_EQ(*format, CalibrationFormat::kOpenCas);
  EXPECT_STREQ(CalibrationFormatName(*format), "opencas");
  auto c = LoadCalibration(path);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_TRUE(c->IsStereo());
  EXPECT_EQ(c->left.width, 640);
  EXPECT_EQ(c->left.height, 480);
  EXPECT_DOUBLE_EQ(c->left.fy, 510);
  EXPECT_EQ(c->left.num_dist, 8);
  EXPECT_DOUBLE_EQ(c->left.dist[7], 0.04);
  EXPECT_DOUBLE_EQ(c->right->cx, 330);
  EXPECT_DOUBLE_EQ(c->right->dist[5], 0.1);
  EXPECT_NEAR(c->right_from_left->translation.x(), -4.5, 1e-12);
}

TEST(OpenCasCalibration, RefusesTruncatedAndInconsistentFiles) {
  EXPECT_FALSE(LoadCalibration(WriteText("short.txt", "RAT\n2\n 640 480 500 0 320\n")).ok());
  std::string moved_left = kTwoCameras;
  moved_left.replace(moved_left.find("  0 0 0\n"), 8, "  1 0 0\n");  // the first camera is not the origin
  auto c = LoadCalibration(WriteText("moved.txt", moved_left));
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("identity"), std::string::npos) << c.status().message();
  std::string bad_size = kTwoCameras;
  bad_size.replace(bad_size.find(" 640 480"), 8, " -64 480");
  EXPECT_FALSE(LoadCalibration(WriteText("size.txt", bad_size)).ok());
}

TEST(OpenCasCalibration, RealFileKeepsAllEightCoefficients) {
  const fs::path path = fs::path(TWINLABEL_SHARED_DATA_DIR) / "opencas-stereo-sd22/Stereo_SD_d_complete_22_Calibration.txt";
  if (!fs::exists(path)) GTEST_SKIP() << "needs ../shared/data/opencas-stereo-sd22";
  auto c = LoadCalibration(path.string());
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_TRUE(c->IsStereo());
  EXPECT_EQ(c->left.width, 720);
  EXPECT_EQ(c->left.height, 576);
  EXPECT_NEAR(c->left.fx, 439.1244812012, 1e-9);
  EXPECT_EQ(c->left.num_dist, 8);
  // The scikit-surgery split of the same calibration (calib.left.distortion.txt) keeps only k1..k3.
  EXPECT_NEAR(c->left.dist[5], -0.2972929180, 1e-9);
  EXPECT_NEAR(c->right->dist[7], -19.3593158722, 1e-9);
  EXPECT_NEAR(c->right_from_left->translation.norm(), 4.38, 0.01);
}

}  // namespace
}  // namespace twinlabel
