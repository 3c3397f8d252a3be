// Known-answer tests of the calibration readers on the real third-party sets in ../shared/data.
#include <gtest/gtest.h>

#include <filesystem>

#include "assets/calibration_formats.h"
#include "assets/calibration_io.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

fs::path Data(const std::string& relative) { return fs::path(TWINLABEL_SHARED_DATA_DIR) / relative; }

#define REQUIRE_DATA(path)                                                            \
  if (!fs::exists(path)) GTEST_SKIP() << "shared test data not found: " << (path)

std::vector<Eigen::Vector3d> ReadPoints3(const fs::path& path) {
  auto m = ReadMatrixFile(path.string());
  EXPECT_TRUE(m.ok()) << m.status().message();
  std::vector<Eigen::Vector3d> out;
  for (int r = 0; m.ok() && r < m->rows(); ++r) out.emplace_back((*m)(r, 0), (*m)(r, 1), (*m)(r, 2));
  return out;
}

std::vector<Eigen::Vector2d> ReadPoints2(const fs::path& path) {
  auto m = ReadMatrixFile(path.string());
  EXPECT_TRUE(m.ok()) << m.status().message();
  std::vector<Eigen::Vector2d> out;
  for (int r = 0; m.ok() && r < m->rows(); ++r) out.emplace_back((*m)(r, 0), (*m)(r, 1));
  return out;
}

// Mean and max distance (px) between the model points projected with cam_from_board and the detected corners.
std::pair<double, double> ReprojectionError(const CameraModel& cam, const Rigid3& cam_from_board,
                                            const std::vector<Eigen::Vector3d>& model,
                                            const std::vector<Eigen::Vector2d>& detected) {
  double sum = 0.0, worst = 0.0;
  for (size_t i = 0; i < model.size(); ++i) {
    const double e = (cam.Project(cam_from_board * model[i]) - detected[i]).norm();
    sum += e;
    worst = std::max(worst, e);
  }
  return {sum / static_cast<double>(model.size()), worst};
}

TEST(CalibrationData, UclLaparoscopeChessboardReprojects) {
  const fs::path root = Data("ucl-lap-chessboard");
  REQUIRE_DATA(root);
  auto calibration = LoadCalibration((root / "calib").string(), 1920, 1080);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  ASSERT_TRUE(calibration->IsStereo());
  const CameraModel& left = calibration->left;
  EXPECT_NEAR(left.fx, 2012.186314, 1e-6);
  EXPECT_NEAR(left.fy, 2017.966019, 1e-6);
  EXPECT_NEAR(left.cx, 944.7173708, 1e-7);
  EXPECT_NEAR(left.cy, 617.1093984, 1e-7);
  ASSERT_EQ(left.num_dist, 4);
  EXPECT_NEAR(left.dist[0], -0.2690426302, 1e-12);
  EXPECT_NEAR(left.dist[3], -0.001639181104, 1e-12);
  EXPECT_NEAR(calibration->right->fx, 2037.233928, 1e-6);
  EXPECT_NEAR(calibration->right->cy, 548.0675962, 1e-7);
  // calib.l2r.4x4 is right_from_left: translation (-4.631, 0.269, 1.300) mm, baseline 4.818 mm.
  EXPECT_LT((calibration->right_from_left->translation - Eigen::Vector3d(-4.631472, 0.268695, 1.300256)).norm(), 1e-6);
  EXPECT_NEAR(calibration->right_from_left->translation.norm(), 4.818, 1e-3);
  // calib.r2l.txt is its inverse (to the 6 printed decimals).
  auto r2l = ReadMatrixFile((root / "calib/calib.r2l.txt").string());
  ASSERT_TRUE(r2l.ok());
  const Eigen::Matrix4d product = calibration->right_from_left->ToMatrix4() * Eigen::Matrix4d(*r2l);
  EXPECT_LT((product - Eigen::Matrix4d::Identity()).norm(), 2e-4);

  const auto model = ReadPoints3(root / "points/chessboard_14_10_3.txt");
  ASSERT_EQ(model.size(), 140u);
  for (const std::string side : {"left", "right"}) {
    auto pose = ReadMatrixFile((root / ("calib/" + side + "-1095.extrinsic.txt")).string());
    ASSERT_TRUE(pose.ok());
    const Rigid3 cam_from_board = Rigid3::FromMatrix4(Eigen::Matrix4d(*pose));
    const auto detected = ReadPoints2(root / ("points/" + side + "-1095.png.points.txt"));
    ASSERT_EQ(detected.size(), 140u);
    const CameraModel& cam = side == "left" ? calibration->left : *calibration->right;
    const auto [mean, worst] = ReprojectionError(cam, cam_from_board, model, detected);
    std::printf("[ ucl-lap-chessboard ] %s-1095: mean %.3f px, max %.3f px over 140 corners\n", side.c_str(), mean,
                worst);
    EXPECT_LT(mean, 0.6) << side;
    EXPECT_GT(mean, 0.3) << side;  // the stated known answer is ~0.52 px: a much smaller value would be suspicious
    EXPECT_LT(worst, 2.0) << side;
  }
  // The left pose carried to the right camera with the stereo extrinsics also explains the right corners.
  auto left_pose = ReadMatrixFile((root / "calib/left-1095.extrinsic.txt").string());
  const Rigid3 right_from_board = *calibration->right_from_left * Rigid3::FromMatrix4(Eigen::Matrix4d(*left_pose));
  const auto [mean_carried, worst_carried] =
      ReprojectionError(*calibration->right, right_from_board, model, ReadPoints2(root / "points/right-1095.png.points.txt"));
  std::printf("[ ucl-lap-chessboard ] left pose via right_from_left: mean %.3f px, max %.3f px\n", mean_carried,
              worst_carried);
  EXPECT_LT(mean_carried, 3.0);  // the inverse direction of l2r would put the board ~9.6 mm off: ~150 px
}

TEST(CalibrationData, OpenCvSampleIntrinsics) {
  const fs::path root = Data("opencv-stereo-chessboard");
  REQUIRE_DATA(root);
  auto left = LoadCalibration((root / "left_intrinsics.yml").string());
  ASSERT_TRUE(left.ok()) << left.status().message();
  EXPECT_EQ(left->left.width, 640);
  EXPECT_EQ(left->left.height, 480);
  EXPECT_NEAR(left->left.fx, 535.9157, 1e-4);
  EXPECT_NEAR(left->left.fy, 535.9157, 1e-4);
  EXPECT_NEAR(left->left.cx, 342.2832, 1e-4);
  EXPECT_NEAR(left->left.cy, 235.5708, 1e-4);
  ASSERT_EQ(left->left.num_dist, 5);
  const double expected[5] = {-0.266373, -0.0385889, 0.00178319, -0.000281221, 0.238392};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(left->left.dist[i], expected[i], 1e-6) << i;
  EXPECT_FALSE(left->IsStereo());

  // stereo_calib's intrinsics.yml has no size and no extrinsics.yml beside it here: two cameras, no extrinsics.
  EXPECT_EQ(*DetectCalibrationFormat((root / "intrinsics.yml").string()), CalibrationFormat::kOpenCvStereoCalib);
  EXPECT_FALSE(LoadCalibration((root / "intrinsics.yml").string()).ok());
  auto stereo = LoadCalibration((root / "intrinsics.yml").string(), 640, 480);
  ASSERT_TRUE(stereo.ok()) << stereo.status().message();
  EXPECT_NEAR(stereo->left.fx, 534.8033, 1e-4);
  EXPECT_NEAR(stereo->left.cx, 335.686, 1e-3);
  EXPECT_NEAR(stereo->left.cy, 240.662, 1e-3);
  ASSERT_TRUE(stereo->right.has_value());
  EXPECT_NEAR(stereo->right->cx, 334.557, 1e-3);
  EXPECT_NEAR(stereo->right->cy, 242.053, 1e-3);
  EXPECT_NEAR(stereo->left.dist[0], 0.29589439552724328, 1e-12);
  EXPECT_NEAR(stereo->right->dist[1], -0.11214173641213163, 1e-12);
  EXPECT_FALSE(stereo->IsStereo());
  // calibration.yml is an image list, not a calibration.
  EXPECT_FALSE(LoadCalibration((root / "calibration.yml").string()).ok());
}

TEST(CalibrationData, OtherLaparoscopeSets) {
  struct Case {
    const char* dir;
    int width, height;
    double left_fx, baseline_mm;
    int num_dist;
  };
  const Case cases[] = {
      {"hamlyn-heart-phantom-f7", 360, 288, 391.656525, 5.52, 5},
      {"opencas-stereo-sd22", 720, 576, 439.1244812012, 4.38, 5},
      {"sksimage-stereo-rectify-gt/opencv-left01-right01", 640, 480, 536.16480032959214, 100.3145, 4},
      {"sksimage-stereo-rectify-gt/ucl-interlaced-chessboard", 1920, 540, 1938.28040666091, 3.989, 4},
  };
  int checked = 0;
  for (const Case& c : cases) {
    const fs::path root = Data(c.dir);
    if (!fs::exists(root)) continue;
    auto calibration = LoadCalibration(root.string(), c.width, c.height);
    ASSERT_TRUE(calibration.ok()) << c.dir << ": " << calibration.status().message();
    ASSERT_TRUE(calibration->IsStereo()) << c.dir;
    EXPECT_EQ(*DetectCalibrationFormat(root.string()), CalibrationFormat::kScikitSurgery);
    EXPECT_NEAR(calibration->left.fx, c.left_fx, 1e-9) << c.dir;
    EXPECT_EQ(calibration->left.num_dist, c.num_dist) << c.dir;
    EXPECT_NEAR(calibration->right_from_left->translation.norm(), c.baseline_mm, 0.01) << c.dir;
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "shared test data not found under " << TWINLABEL_SHARED_DATA_DIR;
}

TEST(CalibrationData, MonoWebcamSet) {
  const fs::path root = Data("bard-webcam-chessboard-calib");
  REQUIRE_DATA(root);
  // The folder also holds per-view calib.extrinsics.N.txt board poses, which are not stereo extrinsics.
  auto calibration = LoadCalibration((root / "calib.intrinsics.txt").string(), 640, 480);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  EXPECT_FALSE(calibration->IsStereo());
  EXPECT_NEAR(calibration->left.fx, 608.67179504, 1e-9);
  EXPECT_NEAR(calibration->left.cy, 231.29247171, 1e-9);
  EXPECT_NEAR(calibration->left.dist[4], 0.19656551, 1e-12);
  // Every view reprojects with its stored extrinsics (the stated RMS over 12 views is 1.41 px).
  double sum_sq = 0.0;
  int n = 0;
  for (int view = 0; view < 12; ++view) {
    auto pose = ReadMatrixFile((root / ("calib.extrinsics." + std::to_string(view) + ".txt")).string());
    auto object = ReadMatrixFile((root / ("calib.object_points." + std::to_string(view) + ".txt")).string());
    auto image = ReadMatrixFile((root / ("calib.image_points." + std::to_string(view) + ".txt")).string());
    ASSERT_TRUE(pose.ok() && object.ok() && image.ok()) << view;
    const Rigid3 cam_from_board = Rigid3::FromMatrix4(Eigen::Matrix4d(*pose));
    for (int i = 0; i < object->rows(); ++i) {
      const Eigen::Vector3d p((*object)(i, 0), (*object)(i, 1), (*object)(i, 2));
      const Eigen::Vector2d uv((*image)(i, 0), (*image)(i, 1));
      sum_sq += (calibration->left.Project(cam_from_board * p) - uv).squaredNorm();
      ++n;
    }
  }
  const double rms = std::sqrt(sum_sq / n);
  std::printf("[ bard-webcam ] RMS %.3f px over %d points\n", rms, n);
  EXPECT_EQ(n, 1680);
  EXPECT_NEAR(rms, 1.41, 0.05);
}

}  // namespace
}  // namespace twinlabel
