// End-to-end tests of `twinlabel calibrate`: rendered boards with a known camera (mono and stereo), a real set when
// ../shared/data is there, and bad input that must fail with a clear message and write nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "assets/calibration_io.h"
#include "tests/app/cli_test_util.h"
#include "tests/assets/camera_calibration_render.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

CameraModel LeftCamera() {
  Eigen::Matrix3d K;
  K << 600, 0, 322.5, 0, 598, 236.0, 0, 0, 1;
  return *CameraModel::FromK(K, 640, 480, {-0.15, 0.03, 0, 0, 0});
}

CameraModel RightCamera() {
  Eigen::Matrix3d K;
  K << 610, 0, 316.0, 0, 609, 244.0, 0, 0, 1;
  return *CameraModel::FromK(K, 640, 480, {-0.12, 0.02, 0, 0, 0});
}

// right_from_left of the rendered rig: 40 mm to the side, turned 3 degrees about y.
Rigid3 RightFromLeft() {
  return Rigid3(Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                Eigen::Vector3d(-40, 0.5, 1.0));
}

class CalibrateCli : public ::testing::Test {
 protected:
  testing::CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, dir_); }

  // The 9x6, 25 mm chessboard seen from the eight test poses by the left and right cameras (rendered once).
  static const std::vector<cv::Mat>& Images(bool right_camera) {
    if (right_camera) {
      static const std::vector<cv::Mat> right_images = Render(true);
      return right_images;
    }
    static const std::vector<cv::Mat> left_images = Render(false);
    return left_images;
  }
  static std::vector<cv::Mat> Render(bool right_camera) {
    const BoardSpec spec = *ParseBoardSpec("chessboard:9x6:25");
    const testing::BoardTexture texture = testing::ChessboardTexture(spec, 8);
    const testing::BoardRenderer renderer(right_camera ? RightCamera() : LeftCamera());
    const Rigid3 rl = RightFromLeft();
    std::vector<cv::Mat> images;
    for (const auto& [R, t] : testing::EightPoses({100, 62.5, 0})) {
      if (!right_camera) {
        images.push_back(renderer.Render(texture, R, t));
      } else {
        images.push_back(renderer.Render(texture, rl.RotationMatrix() * R, rl.RotationMatrix() * t + rl.translation));
      }
    }
    return images;
  }

  // Writes the first `count` views into `folder` (view01.png ...), and the right camera's into `right_folder`.
  void RenderViews(const fs::path& folder, const fs::path& right_folder = {}, int count = 8) const {
    fs::create_directories(folder);
    for (int i = 0; i < count; ++i) {
      const std::string name = cv::format("view%02d.png", i + 1);
      ASSERT_TRUE(cv::imwrite((folder / name).string(), Images(false)[i]));
      if (!right_folder.empty()) {
        fs::create_directories(right_folder);
        ASSERT_TRUE(cv::imwrite((right_folder / name).string(), Images(true)[i]));
      }
    }
  }

  // No calibration and no coverage picture in the output folder.
  void ExpectNothingWritten(const fs::path& out_dir) const {
    for (const auto& entry : fs::directory_iterator(out_dir)) ADD_FAILURE() << "written: " << entry.path();
  }

  testing::TestDir scratch_{"calibrate"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(CalibrateCli, MonoFromRenderedBoardsRecoversTheCamera) {
  RenderViews(dir_ / "left");
  fs::create_directories(dir_ / "out");
  const std::string out = (dir_ / "out" / "calib.yaml").string();
  const auto r = Run("calibrate " + (dir_ / "left").string() + " --board chessboard:9x6:25 --out " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_FALSE(doc["stereo"].get<bool>());
  EXPECT_NEAR(doc["fx"].get<double>(), 600.0, 3.0);
  EXPECT_NEAR(doc["fy"].get<double>(), 598.0, 3.0);
  EXPECT_NEAR(doc["cx"].get<double>(), 322.5, 1.5);
  EXPECT_NEAR(doc["cy"].get<double>(), 236.0, 1.5);
  EXPECT_EQ(doc["dist"].size(), 5u);
  EXPECT_LT(doc["rms"].get<double>(), 0.1);
  EXPECT_EQ(doc["views_found"], 8);
  EXPECT_EQ(doc["views_used"], 8);
  EXPECT_EQ(doc["image_width"], 640);
  ASSERT_EQ(doc["views"].size(), 8u);
  EXPECT_EQ(doc["views"][0]["name"], "view01.png");
  EXPECT_TRUE(doc["views"][0]["kept"].get<bool>());
  EXPECT_TRUE(doc["views"][0]["rms"].is_number());
  auto back = LoadCalibration(out);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_NEAR(back->left.fx, doc["fx"].get<double>(), 1e-9);
  const cv::Mat coverage = cv::imread((dir_ / "out" / "calib.coverage.png").string());
  ASSERT_FALSE(coverage.empty());
  EXPECT_EQ(coverage.size(), cv::Size(640, 480));
  EXPECT_EQ(doc["coverage"], (dir_ / "out" / "calib.coverage.png").string());
}

TEST_F(CalibrateCli, StereoFromRenderedBoardsRecoversTheRig) {
  RenderViews(dir_ / "left", dir_ / "right");
  const std::string out = (dir_ / "rig.yaml").string();
  const auto r = Run("calibrate " + (dir_ / "left").string() + " --right " + (dir_ / "right").string() +
                     " --board chessboard:9x6:25 --out " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_TRUE(doc["stereo"].get<bool>());
  const double baseline = RightFromLeft().translation.norm();
  EXPECT_NEAR(doc["baseline_mm"].get<double>(), baseline, 0.01 * baseline);
  EXPECT_NEAR(doc["T"][0].get<double>(), -40.0, 0.5);
  EXPECT_NEAR(doc["right"]["fx"].get<double>(), 610.0, 3.0);
  EXPECT_NEAR(doc["right"]["cx"].get<double>(), 316.0, 1.5);
  EXPECT_EQ(doc["pairs_used"], 8);
  EXPECT_LT(doc["stereo_rms"].get<double>(), 0.15);
  auto back = LoadCalibration(out);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_TRUE(back->IsStereo());
  ASSERT_TRUE(back->Q.has_value());
  EXPECT_NEAR(back->right_from_left->translation.x(), doc["T"][0].get<double>(), 1e-9);
  cv::FileStorage fs(out, cv::FileStorage::READ);
  for (const char* key : {"R1", "R2", "P1", "P2", "Q"}) EXPECT_FALSE(fs[key].empty()) << key;
  EXPECT_TRUE(fs::exists(dir_ / "rig.coverage.png"));
  EXPECT_TRUE(fs::exists(dir_ / "rig.coverage.right.png"));
}

TEST_F(CalibrateCli, BadInputFailsClearlyAndWritesNothing) {
  fs::create_directories(dir_ / "out");
  const std::string out = " --out " + (dir_ / "out" / "c.yaml").string();
  // Too few views: two images with the board.
  RenderViews(dir_ / "two", {}, 2);
  auto r = Run("calibrate " + (dir_ / "two").string() + " --board chessboard:9x6:25" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("only 2 usable views"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("board found in 2 of 2 images"), std::string::npos) << r.err;
  // No corners anywhere (and a board spec that does not match the rendered board).
  fs::create_directories(dir_ / "blank");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir_ / "blank" / cv::format("b%d.png", i)).string(), cv::Mat(120, 160, CV_8U, cv::Scalar(90 + i)));
  r = Run("calibrate " + (dir_ / "blank").string() + " --board chessboard:9x6:25" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no board corners found in any of the 3 images"), std::string::npos) << r.err;
  r = Run("calibrate " + (dir_ / "two").string() + " --board chessboard:7x5:25" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no board corners found"), std::string::npos) << r.err;
  // Mixed sizes: the offending file is named.
  RenderViews(dir_ / "mixed", {}, 3);
  cv::imwrite((dir_ / "mixed" / "view99.png").string(), cv::Mat(240, 320, CV_8U, cv::Scalar(128)));
  r = Run("calibrate " + (dir_ / "mixed").string() + " --board chessboard:9x6:25" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("view99.png is 320x240"), std::string::npos) << r.err;
  // An unreadable board spec is a usage error.
  r = Run("calibrate " + (dir_ / "mixed").string() + " --board chessboard:9x6" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("chessboard:COLSxROWS:SQUARE_MM"), std::string::npos) << r.err;
  r = Run("calibrate " + (dir_ / "mixed").string() + " --board charuco:5x7:10:8:DICT_NOPE" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown ArUco dictionary"), std::string::npos) << r.err;
  // Left and right counts that do not pair up.
  RenderViews(dir_ / "l3", {}, 3);
  r = Run("calibrate " + (dir_ / "l3").string() + " --right " + (dir_ / "two").string() +
          " --board chessboard:9x6:25" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("do not pair up"), std::string::npos) << r.err;
  ExpectNothingWritten(dir_ / "out");
  EXPECT_TRUE(r.out.empty());
}

// OpenCV's left chessboard set through the command line with our defaults and fx = fy as the reference
// (535.9157, c (342.2832, 235.5708)): measured 532.90 (0.56 % low, see the assets test for why), held to 1 % and
// 2 px.
TEST_F(CalibrateCli, OpenCvLeftSetKnownAnswer) {
  const fs::path data = fs::path(TWINLABEL_SHARED_DATA_DIR) / "opencv-stereo-chessboard";
  if (!fs::is_directory(data)) GTEST_SKIP() << data << " is absent (see ../shared/data/SOURCES.md)";
  fs::create_directories(dir_ / "left");
  for (const auto& entry : fs::directory_iterator(data)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("left", 0) == 0 && entry.path().extension() == ".jpg")
      fs::create_symlink(entry.path(), dir_ / "left" / name);
  }
  const auto r = Run("calibrate " + (dir_ / "left").string() + " --board chessboard:9x6:25 --fix-aspect --out " +
                     (dir_ / "c.yaml").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_NEAR(doc["fx"].get<double>(), 535.9157, 0.01 * 535.9157);
  EXPECT_DOUBLE_EQ(doc["fx"].get<double>(), doc["fy"].get<double>());
  EXPECT_NEAR(doc["cx"].get<double>(), 342.2832, 2.0);
  EXPECT_NEAR(doc["cy"].get<double>(), 235.5708, 2.0);
  EXPECT_EQ(doc["views_found"], 13);
}

// The UCL laparoscope's 10-frame chessboard video (1920x1080, 14x10 inner corners, 3 mm) with 4 distortion terms
// as the reference: frame 1 repeats frame 0 and is skipped; the other 9 give the reference left camera (fx 2012.19,
// fy 2017.97, c (944.72, 617.11)) with focal within 0.5 %, cx within 2 px and cy within 3 px (measured: 0.13 %,
// 0.10 %, 0.7 px, 2.3 px).
TEST_F(CalibrateCli, UclLaparoscopeVideoKnownAnswer) {
  const fs::path video = fs::path(TWINLABEL_SHARED_DATA_DIR) / "ucl-lap-chessboard" / "video" / "left.ogv";
  if (!fs::exists(video)) GTEST_SKIP() << video << " is absent (see ../shared/data/SOURCES.md)";
  const auto r = Run("calibrate " + video.string() + " --board chessboard:14x10:3 --dist-coeffs 4 --out " +
                     (dir_ / "lap.yaml").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_NEAR(doc["fx"].get<double>(), 2012.186314, 0.005 * 2012.19);
  EXPECT_NEAR(doc["fy"].get<double>(), 2017.966019, 0.005 * 2017.97);
  EXPECT_NEAR(doc["cx"].get<double>(), 944.7173708, 2.0);
  EXPECT_NEAR(doc["cy"].get<double>(), 617.1093984, 3.0);
  EXPECT_EQ(doc["frames_scanned"], 10);
  EXPECT_EQ(doc["views_used"], 9);
  EXPECT_EQ(doc["dist"].size(), 4u);
  EXPECT_NE(doc["views"][1]["reason"].get<std::string>().find("near-duplicate of frame 0"), std::string::npos)
      << doc["views"][1];
}

}  // namespace
}  // namespace twinlabel
