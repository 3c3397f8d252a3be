#include "assets/calibration_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "assets/calibration_formats.h"
#include "assets/calibration_size.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the build tree for this test's files.
fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(TWINLABEL_BINARY_DIR) / "test_tmp" / "calibration_io" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

Calibration StereoExample() {
  Eigen::Matrix3d K1, K2;
  K1 << 2012.186314, 0, 944.7173708, 0, 2017.966019, 617.1093984, 0, 0, 1;
  K2 << 2037.233928, 0, 1051.112809, 0, 2052.018948, 548.0675962, 0, 0, 1;
  Calibration c;
  c.left = *CameraModel::FromK(K1, 1920, 1080, {-0.269, 0.156, 0.0032, -0.0016, 0.01});
  c.right = *CameraModel::FromK(K2, 1920, 1080, {-0.253, 0.126, -0.006, 0.0003, 0.0, 0.001, -0.002, 0.0005});
  c.right_from_left = Rigid3(Eigen::AngleAxisd(0.034, Eigen::Vector3d(0.66, -0.75, 0.0).normalized()).toRotationMatrix(),
                             Eigen::Vector3d(-4.631472, 0.268695, 1.300256));
  return c;
}

void ExpectSameCamera(const CameraModel& a, const CameraModel& b, double tol = 1e-12) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_NEAR(a.fx, b.fx, tol);
  EXPECT_NEAR(a.fy, b.fy, tol);
  EXPECT_NEAR(a.cx, b.cx, tol);
  EXPECT_NEAR(a.cy, b.cy, tol);
  ASSERT_EQ(a.num_dist, b.num_dist);
  for (int i = 0; i < a.num_dist; ++i) EXPECT_NEAR(a.dist[i], b.dist[i], tol) << i;
}

TEST(CalibrationIo, SaveLoadRoundTripYamlAndXml) {
  const fs::path dir = TempDir("roundtrip");
  const Calibration c = StereoExample();
  for (const char* name : {"calib.yaml", "calib.xml"}) {
    const std::string path = (dir / name).string();
    ASSERT_TRUE(SaveCalibration(path, c).ok());
    auto loaded = LoadCalibration(path);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    ASSERT_TRUE(loaded->IsStereo());
    ExpectSameCamera(loaded->left, c.left);
    ExpectSameCamera(*loaded->right, *c.right);
    EXPECT_TRUE(loaded->right_from_left->IsApprox(*c.right_from_left, 1e-12, 1e-12));
    EXPECT_EQ(*DetectCalibrationFormat(path), CalibrationFormat::kOpenCvFileStorage);
  }
  // Mono round trip, and the written YAML uses the documented keys.
  Calibration mono;
  mono.left = c.left;
  const std::string path = (dir / "mono.yml").string();
  ASSERT_TRUE(SaveCalibration(path, mono).ok());
  cv::FileStorage fs(path, cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 1920);
  cv::Mat K;
  fs["camera_matrix"] >> K;
  EXPECT_DOUBLE_EQ(K.at<double>(0, 2), c.left.cx);
  EXPECT_TRUE(fs["R"].empty());
  auto loaded = LoadCalibration(path);
  ASSERT_TRUE(loaded.ok());
  EXPECT_FALSE(loaded->IsStereo());
  ExpectSameCamera(loaded->left, c.left);
}

TEST(CalibrationIo, NoDistortionRoundTrips) {
  const fs::path dir = TempDir("nodist");
  Calibration c;
  c.left = StereoExample().left.WithoutDistortion();
  ASSERT_TRUE(SaveCalibration((dir / "c.yaml").string(), c).ok());
  auto loaded = LoadCalibration((dir / "c.yaml").string());
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_FALSE(loaded->left.HasDistortion());
  EXPECT_DOUBLE_EQ(loaded->left.fx, c.left.fx);
  // An explicitly empty distortion matrix also reads as none.
  WriteText(dir / "empty.yaml",
            "%YAML:1.0\nimage_width: 64\nimage_height: 48\n"
            "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [60, 0, 31.5, 0, 60, 23.5, 0, 0, 1]\n"
            "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 0\n   dt: d\n   data: []\n");
  auto empty = LoadCalibration((dir / "empty.yaml").string());
  ASSERT_TRUE(empty.ok()) << empty.status().message();
  EXPECT_EQ(empty->left.num_dist, 0);
}

TEST(CalibrationIo, SaveRejectsHalfStereo) {
  Calibration c = StereoExample();
  c.right_from_left.reset();
  EXPECT_FALSE(SaveCalibration((TempDir("half") / "c.yaml").string(), c).ok());
}

TEST(CalibrationIo, ReadsOpenCvStereoCalibPair) {
  const fs::path dir = TempDir("stereo_calib");
  const Calibration c = StereoExample();
  {
    cv::FileStorage fs((dir / "intrinsics.yml").string(), cv::FileStorage::WRITE);
    cv::Mat K1, K2;
    cv::eigen2cv(c.left.K(), K1);
    cv::eigen2cv(c.right->K(), K2);
    fs << "M1" << K1 << "D1" << cv::Mat(c.left.Distortion()).t() << "M2" << K2 << "D2"
       << cv::Mat(c.right->Distortion()).t();
    cv::FileStorage ex((dir / "extrinsics.yml").string(), cv::FileStorage::WRITE);
    cv::Mat R, T;
    cv::eigen2cv(Eigen::Matrix3d(c.right_from_left->RotationMatrix()), R);
    cv::eigen2cv(Eigen::Vector3d(c.right_from_left->translation), T);
    ex << "R" << R << "T" << T;
  }
  // No size in stereo_calib files: without a hint it is an error that says so.
  auto no_size = LoadCalibration((dir / "intrinsics.yml").string());
  ASSERT_FALSE(no_size.ok());
  EXPECT_NE(no_size.status().message().find("size"), std::string::npos) << no_size.status().message();
  for (const fs::path& p : {dir / "intrinsics.yml", dir / "extrinsics.yml", dir}) {
    auto loaded = LoadCalibration(p.string(), 1920, 1080);
    ASSERT_TRUE(loaded.ok()) << p << ": " << loaded.status().message();
    ASSERT_TRUE(loaded->IsStereo());
    ExpectSameCamera(loaded->left, c.left);
    ExpectSameCamera(*loaded->right, *c.right);
    EXPECT_TRUE(loaded->right_from_left->IsApprox(*c.right_from_left, 1e-12, 1e-12));
  }
  EXPECT_EQ(*DetectCalibrationFormat((dir / "intrinsics.yml").string()), CalibrationFormat::kOpenCvStereoCalib);
}

TEST(CalibrationIo, ReadsRosCameraInfo) {
  const fs::path dir = TempDir("ros");
  WriteText(dir / "left.yaml",
            "image_width: 640\n"
            "image_height: 480\n"
            "camera_name: narrow_stereo/left\n"
            "camera_matrix:\n"
            "  rows: 3\n"
            "  cols: 3\n"
            "  data: [430.215550, 0.000000, 306.691343, 0.000000, 430.531693, 227.224800, 0.000000, 0.000000, 1.000000]\n"
            "distortion_model: plumb_bob\n"
            "distortion_coefficients:\n"
            "  rows: 1\n"
            "  cols: 5\n"
            "  data: [-0.337586, 0.111222, -0.000119, -0.000055, 0.000000]\n"
            "rectification_matrix:\n"
            "  rows: 3\n"
            "  cols: 3\n"
            "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
            "projection_matrix:\n"
            "  rows: 3\n"
            "  cols: 4\n"
            "  data: [356.5, 0, 306.3, 0, 0, 389.8, 227.9, 0, 0, 0, 1, 0]\n");
  EXPECT_EQ(*DetectCalibrationFormat((dir / "left.yaml").string()), CalibrationFormat::kRosCameraInfo);
  auto c = LoadCalibration((dir / "left.yaml").string());
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->left.width, 640);
  EXPECT_EQ(c->left.height, 480);
  EXPECT_DOUBLE_EQ(c->left.fx, 430.215550);
  EXPECT_DOUBLE_EQ(c->left.cy, 227.224800);
  ASSERT_EQ(c->left.num_dist, 5);
  EXPECT_DOUBLE_EQ(c->left.dist[0], -0.337586);
  EXPECT_DOUBLE_EQ(c->left.dist[3], -0.000055);
  EXPECT_FALSE(c->IsStereo());

  WriteText(dir / "rational.yaml",
            "image_width: 1280\nimage_height: 720\n"
            "camera_matrix: {rows: 3, cols: 3, data: [900, 0, 640, 0, 901, 360, 0, 0, 1]}\n"
            "distortion_model: rational_polynomial\n"
            "distortion_coefficients: {rows: 1, cols: 8, data: [0.1, -0.2, 0.001, 0.002, 0.05, 0.01, -0.02, 0.03]}\n");
  auto r = LoadCalibration((dir / "rational.yaml").string());
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->left.num_dist, 8);
  EXPECT_DOUBLE_EQ(r->left.dist[7], 0.03);
  EXPECT_DOUBLE_EQ(r->left.fy, 901);

  WriteText(dir / "fisheye.yaml",
            "image_width: 1280\nimage_height: 720\n"
            "camera_matrix: {rows: 3, cols: 3, data: [900, 0, 640, 0, 901, 360, 0, 0, 1]}\n"
            "distortion_model: equidistant\n"
            "distortion_coefficients: {rows: 1, cols: 4, data: [0.1, -0.2, 0.001, 0.002]}\n");
  auto f = LoadCalibration((dir / "fisheye.yaml").string());
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("fisheye"), std::string::npos) << f.status().message();

  WriteText(dir / "wrongcount.yaml",
            "image_width: 1280\nimage_height: 720\n"
            "camera_matrix: {rows: 3, cols: 3, data: [900, 0, 640, 0, 901, 360, 0, 0, 1]}\n"
            "distortion_model: rational_polynomial\n"
            "distortion_coefficients: {rows: 1, cols: 5, data: [0.1, -0.2, 0.001, 0.002, 0]}\n");
  EXPECT_FALSE(LoadCalibration((dir / "wrongcount.yaml").string()).ok());
}

TEST(CalibrationIo, ReadsScikitSurgeryTextSetGivenFolderOrFile) {
  const fs::path dir = TempDir("sks");
  WriteText(dir / "calib.left.intrinsics.txt", "800 0 320\n0 810 240\n0 0 1\n");
  WriteText(dir / "calib.left.distortion.txt", "-0.1 0.01 0.001 0.002 0.0\n");
  WriteText(dir / "calib.right.intrinsics.txt", "805 0 330\n0 812 245\n0 0 1\n");
  WriteText(dir / "calib.right.distortion.txt", "-0.11 0.02 0.0 0.0\n");
  // r2l only: left_from_right, so right_from_left is its inverse.
  const Rigid3 left_from_right(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                               Eigen::Vector3d(5.0, 0.1, -0.2));
  std::ostringstream m;
  m.precision(17);
  m << left_from_right.ToMatrix4() << "\n";
  WriteText(dir / "calib.r2l.txt", m.str());
  for (const fs::path& p : {dir, dir / "calib.left.intrinsics.txt", dir / "calib.r2l.txt"}) {
    auto c = LoadCalibration(p.string(), 640, 480);
    ASSERT_TRUE(c.ok()) << p << ": " << c.status().message();
    ASSERT_TRUE(c->IsStereo());
    EXPECT_DOUBLE_EQ(c->left.fy, 810);
    EXPECT_EQ(c->left.num_dist, 5);
    EXPECT_EQ(c->right->num_dist, 4);
    EXPECT_DOUBLE_EQ(c->right->cx, 330);
    EXPECT_TRUE(c->right_from_left->IsApprox(left_from_right.Inverse(), 1e-12, 1e-12));
  }
  // An l2r file wins over r2l: it is right_from_left as stored.
  const Rigid3 l2r(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-4.0, 0, 0));
  std::ostringstream m2;
  m2 << l2r.ToMatrix4() << "\n";
  WriteText(dir / "calib.l2r.4x4", m2.str());
  auto c = LoadCalibration(dir.string(), 640, 480);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->right_from_left->IsApprox(l2r, 1e-12, 1e-12));
  // No size in the text files and no hint.
  EXPECT_FALSE(LoadCalibration(dir.string()).ok());
  CalibrationReadOptions unsized;
  unsized.allow_unknown_size = true;
  auto described = ReadCalibration(dir.string(), unsized);
  ASSERT_TRUE(described.ok()) << described.status().message();
  EXPECT_EQ(described->left.width, 0);
}

TEST(CalibrationIo, ReadsReprojectionMatrixQ) {
  // Q from cv::stereoRectify must give back the rectified cameras P1/P2.
  const Calibration c = StereoExample();
  cv::Mat K1, K2, R, T, R1, R2, P1, P2, Q;
  cv::eigen2cv(c.left.K(), K1);
  cv::eigen2cv(c.right->K(), K2);
  cv::eigen2cv(Eigen::Matrix3d(c.right_from_left->RotationMatrix()), R);
  cv::eigen2cv(Eigen::Vector3d(c.right_from_left->translation), T);
  cv::stereoRectify(K1, cv::Mat(c.left.Distortion()), K2, cv::Mat(c.right->Distortion()), cv::Size(1920, 1080), R, T,
                    R1, R2, P1, P2, Q, 0, 0.0);
  Eigen::Matrix4d q;
  cv::cv2eigen(Q, q);
  const fs::path dir = TempDir("q");
  std::ostringstream text;
  text.precision(17);
  text << q << "\n";
  WriteText(dir / "Q.txt", text.str());
  EXPECT_EQ(*DetectCalibrationFormat((dir / "Q.txt").string()), CalibrationFormat::kReprojectionQ);
  auto fromq = LoadCalibration((dir / "Q.txt").string(), 1920, 1080);
  ASSERT_TRUE(fromq.ok()) << fromq.status().message();
  ASSERT_TRUE(fromq->IsStereo());
  EXPECT_NEAR(fromq->left.fx, P1.at<double>(0, 0), 1e-9);
  EXPECT_NEAR(fromq->left.cx, P1.at<double>(0, 2), 1e-9);
  EXPECT_NEAR(fromq->left.cy, P1.at<double>(1, 2), 1e-9);
  EXPECT_NEAR(fromq->right->cx, P2.at<double>(0, 2), 1e-9);
  EXPECT_NEAR(fromq->right_from_left->translation.x(), P2.at<double>(0, 3) / P2.at<double>(0, 0), 1e-9);
  EXPECT_NEAR(fromq->right_from_left->translation.norm(), c.right_from_left->translation.norm(), 1e-9);
  ASSERT_TRUE(fromq->Q.has_value());
  // A rectified pair: disparity d at pixel (u, v) reprojects with Q to the point the two cameras see.
  const Eigen::Vector3d p(12, -8, 140);
  const Eigen::Vector2d ul = fromq->left.Project(p);
  const Eigen::Vector2d ur = fromq->right->Project(*fromq->right_from_left * p);
  EXPECT_NEAR(ul.y(), ur.y(), 1e-9);
  const Eigen::Vector4d X = *fromq->Q * Eigen::Vector4d(ul.x(), ul.y(), ul.x() - ur.x(), 1.0);
  EXPECT_LT((X.head<3>() / X(3) - p).norm(), 1e-6);
}

TEST(CalibrationIo, ActionableErrors) {
  const fs::path dir = TempDir("errors");
  EXPECT_FALSE(LoadCalibration((dir / "missing.yaml").string()).ok());
  WriteText(dir / "pose.txt", "1 0 0 5\n0 1 0 0\n0 0 1 100\n0 0 0 1\n");
  auto pose = LoadCalibration((dir / "pose.txt").string());
  ASSERT_FALSE(pose.ok());
  EXPECT_NE(pose.status().message().find("rigid transform"), std::string::npos) << pose.status().message();
  WriteText(dir / "other.yaml", "%YAML:1.0\nfoo: 1\nbar: [1, 2]\n");
  auto other = LoadCalibration((dir / "other.yaml").string());
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("foo"), std::string::npos) << other.status().message();
  WriteText(dir / "garbage.txt", "hello world\n");
  EXPECT_FALSE(LoadCalibration((dir / "garbage.txt").string()).ok());
  WriteText(dir / "bad_k.yaml", "%YAML:1.0\nimage_width: 10\nimage_height: 10\ncamera_matrix: [1, 2, 3, 4]\n");
  auto bad_k = LoadCalibration((dir / "bad_k.yaml").string());
  ASSERT_FALSE(bad_k.ok());
  EXPECT_NE(bad_k.status().message().find("3x3"), std::string::npos) << bad_k.status().message();
  const fs::path empty_dir = TempDir("errors_empty");
  EXPECT_FALSE(LoadCalibration(empty_dir.string()).ok());
  // Right camera without R/T.
  WriteText(dir / "half.yaml",
            "%YAML:1.0\nimage_width: 10\nimage_height: 10\ncamera_matrix: [5, 0, 4.5, 0, 5, 4.5, 0, 0, 1]\n"
            "right_camera_matrix: [5, 0, 4.5, 0, 5, 4.5, 0, 0, 1]\n");
  auto half = LoadCalibration((dir / "half.yaml").string());
  ASSERT_FALSE(half.ok());
  EXPECT_NE(half.status().message().find("R and T"), std::string::npos) << half.status().message();
  // A reflection is not a rotation.
  WriteText(dir / "calib.left.intrinsic.txt", "5 0 4.5\n0 5 4.5\n0 0 1\n");
  WriteText(dir / "calib.right.intrinsic.txt", "5 0 4.5\n0 5 4.5\n0 0 1\n");
  WriteText(dir / "calib.l2r.4x4", "-1 0 0 5\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  auto reflection = LoadCalibration(dir.string(), 10, 10);
  ASSERT_FALSE(reflection.ok());
  EXPECT_NE(reflection.status().message().find("rotation"), std::string::npos) << reflection.status().message();
}

TEST(CalibrationIo, FourteenCoefficientsWithZeroTailAreAccepted) {
  const fs::path dir = TempDir("fourteen");
  WriteText(dir / "c.yaml",
            "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
            "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
            "distortion_coefficients: !!opencv-matrix\n   rows: 14\n   cols: 1\n   dt: d\n"
            "   data: [0.1, 0.01, 0, 0, 0.001, 0.02, 0, 0, 0, 0, 0, 0, 0, 0]\n");
  auto c = LoadCalibration((dir / "c.yaml").string());
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->left.num_dist, 8);
  EXPECT_DOUBLE_EQ(c->left.dist[5], 0.02);
}

TEST(CalibrationSize, SameResizeFieldAndOther) {
  const CameraModel cam = StereoExample().left;  // 1920x1080
  EXPECT_TRUE(CheckCalibrationSize(cam, 1920, 1080).ok());
  const CalibrationSizeCheck half = CompareCalibrationSize(cam, 960, 540);
  EXPECT_TRUE(half.pure_resize);
  EXPECT_DOUBLE_EQ(half.scale_x, 0.5);
  EXPECT_NE(half.message.find("0.5"), std::string::npos) << half.message;
  const Status s = CheckCalibrationSize(cam, 960, 540);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("1920x1080"), std::string::npos);
  auto scaled = CameraForVideo(cam, 960, 540);
  ASSERT_TRUE(scaled.ok());
  EXPECT_EQ(scaled->width, 960);
  EXPECT_NEAR(scaled->fx, cam.fx * 0.5, 1e-12);
  EXPECT_FALSE(CameraForVideo(cam, 960, 540, /*allow_resize=*/false).ok());
  // Odd target size: 1280x720 from 1920x1080 is 2/3 exactly; 854x480 is a resize within rounding.
  EXPECT_TRUE(CompareCalibrationSize(cam, 1280, 720).pure_resize);
  EXPECT_TRUE(CompareCalibrationSize(cam, 854, 480).pure_resize);
  // One interlaced field against the full frame.
  const CameraModel field = cam.Scaled(1.0, 0.5);
  const CalibrationSizeCheck f = CompareCalibrationSize(field, 1920, 1080);
  EXPECT_FALSE(f.pure_resize);
  EXPECT_TRUE(f.anisotropic_resize);
  EXPECT_DOUBLE_EQ(f.scale_y, 2.0);
  EXPECT_NE(f.message.find("interlaced"), std::string::npos) << f.message;
  // Another resolution altogether (a 4:3 video).
  const CalibrationSizeCheck other = CompareCalibrationSize(cam, 640, 480);
  EXPECT_FALSE(other.pure_resize || other.anisotropic_resize || other.same_size);
  EXPECT_NE(other.message.find("another resolution"), std::string::npos) << other.message;
  EXPECT_FALSE(CameraForVideo(cam, 640, 480).ok());
}

}  // namespace
}  // namespace twinlabel
