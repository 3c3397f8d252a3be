// Known-answer calibrations on the real sets of ../shared/data (see its SOURCES.md); each test skips, saying why,
// when the data folder is absent. Tolerances are stated with each test and in the README.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "assets/board_detection.h"
#include "assets/camera_calibration.h"

#include <opencv2/calib3d.hpp>

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

const fs::path kData = TWINLABEL_SHARED_DATA_DIR;

#define SKIP_WITHOUT(folder)                                                                          \
  if (!fs::is_directory(kData / (folder))) GTEST_SKIP() << "shared data folder " << (kData / (folder)) \
                                                        << " is absent (see ../shared/data/SOURCES.md)"

std::vector<BoardView> TakenViews(const BoardScan& scan) {
  std::vector<BoardView> views;
  const std::vector<ViewChoice> choice = SelectViews(scan, {});
  for (size_t i = 0; i < scan.frames.size(); ++i)
    if (choice[i].taken) views.push_back(scan.frames[i].view);
  return views;
}

void Print(const char* what, const MonoCalibrationResult& r) {
  const CameraModel& c = r.camera;
  std::printf("%s: fx %.3f fy %.3f cx %.3f cy %.3f dist", what, c.fx, c.fy, c.cx, c.cy);
  for (double d : c.Distortion()) std::printf(" %.5f", d);
  std::printf(" rms %.4f px, %d/%d views\n", r.rms_px, r.views_used, r.views_found);
  for (const ViewQuality& q : r.views)
    if (!q.kept) std::printf("  dropped %s: %s\n", q.name.c_str(), q.reason.c_str());
}

std::vector<std::string> OpenCvLeftFiles() {
  std::vector<std::string> files;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14})
    files.push_back((kData / "opencv-stereo-chessboard" / cv::format("left%02d.jpg", i)).string());
  return files;
}

// OpenCV's left chessboard set (13 views, 9x6 inner corners, 25 mm): the reference left_intrinsics.yml has
// fx = fy = 535.9157, c = (342.2832, 235.5708), RMS 0.393 px, from OpenCV's calibration sample (fixed aspect ratio,
// cornerSubPix half-window 11, all 13 views). With the sample's settings we reproduce it: focal within 0.1 %,
// centre within 0.5 px.
TEST(CameraCalibrationData, OpenCvLeftChessboardSetWithTheSamplesSettings) {
  SKIP_WITHOUT("opencv-stereo-chessboard");
  const BoardSpec spec = *ParseBoardSpec("chessboard:9x6:25");
  BoardScanOptions scan_options;
  scan_options.detection.subpix_half_window = 11;
  auto scan = ScanBoardImages(OpenCvLeftFiles(), "opencv left", spec, scan_options);
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  EXPECT_EQ(scan->Found(), 13);
  CameraCalibrationOptions options;
  options.fix_aspect_ratio = true;
  options.abs_floor_px = 1e9;  // keep every view, as the sample does
  auto r = CalibrateMono(TakenViews(*scan), spec, cv::Size(640, 480), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  Print("opencv left, sample settings", *r);
  EXPECT_NEAR(r->camera.fx, 535.9157, 0.001 * 535.9157);
  EXPECT_NEAR(r->camera.cx, 342.2832, 0.5);
  EXPECT_NEAR(r->camera.cy, 235.5708, 0.5);
  EXPECT_NEAR(r->rms_px, 0.3926, 0.05);
}

// The same set with our defaults (corner window sized to the board, outlier views dropped, free aspect ratio):
// corners that fit better (RMS 0.18 px against the sample's 0.39 px, whose left02 is off by 1.2 px), and a focal
// length 0.56 % below the reference's. Tolerance: focal within 1 %, centre within 2 px.
TEST(CameraCalibrationData, OpenCvLeftChessboardSetWithOurDefaults) {
  SKIP_WITHOUT("opencv-stereo-chessboard");
  const BoardSpec spec = *ParseBoardSpec("chessboard:9x6:25");
  auto scan = ScanBoardImages(OpenCvLeftFiles(), "opencv left", spec, {});
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  EXPECT_EQ(scan->Found(), 13);
  auto r = CalibrateMono(TakenViews(*scan), spec, cv::Size(640, 480), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  Print("opencv left, defaults", *r);
  EXPECT_NEAR(r->camera.fx, 535.9157, 0.01 * 535.9157);
  EXPECT_NEAR(r->camera.fy, 535.9157, 0.01 * 535.9157);
  EXPECT_NEAR(r->camera.cx, 342.2832, 2.0);
  EXPECT_NEAR(r->camera.cy, 235.5708, 2.0);
  EXPECT_LT(r->rms_px, 0.3);
}

std::vector<cv::Point2f> ReadPoints(const fs::path& path) {
  std::ifstream in(path);
  std::vector<cv::Point2f> points;
  float x, y;
  while (in >> x >> y) points.emplace_back(x, y);
  return points;
}

// Reprojection RMS (px) of a camera over views, each view's board pose fitted by PnP.
double RmsWithCamera(const CameraModel& camera, const std::vector<BoardView>& views, const BoardSpec& spec) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Mat D(camera.Distortion(), true);
  double sum = 0;
  size_t n = 0;
  for (const BoardView& v : views) {
    std::vector<cv::Point3f> object;
    for (int id : v.ids) object.push_back(spec.ObjectPoint(id));
    cv::Mat rvec, tvec;
    cv::solvePnP(object, v.image_points, K, D, rvec, tvec);
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object, rvec, tvec, K, D, projected);
    for (size_t k = 0; k < projected.size(); ++k) sum += std::pow(cv::norm(projected[k] - v.image_points[k]), 2);
    n += projected.size();
  }
  return std::sqrt(sum / n);
}

// The BARD webcam set (12 views, 14x10 inner corners, 6 mm, 640x480). Its published K (fx 608.672, fy 606.134,
// c (323.123, 231.292)) is not the least-squares camera of these views: it reprojects the set's own corners with
// 1.4 px RMS (SOURCES.md), while the solve on the same corners gives fx 628.4 with 0.30 px. So the published focal
// cannot be reached from these 12 views (3.2 % apart). What we check: our detection gives the same camera as the
// set's own corners (focal within 0.5 %, centre within 2 px), our camera fits the views better than the published
// one, and the published focal is within 4 %.
TEST(CameraCalibrationData, WebcamSetAgainstItsPublishedK) {
  SKIP_WITHOUT("bard-webcam-chessboard-calib");
  const fs::path dir = kData / "bard-webcam-chessboard-calib";
  std::vector<std::string> files;
  for (int i = 0; i < 12; ++i) files.push_back((dir / cv::format("calib.images.%d.png", i)).string());
  const BoardSpec spec = *ParseBoardSpec("chessboard:14x10:6");
  auto scan = ScanBoardImages(files, "webcam", spec, {});
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  EXPECT_EQ(scan->Found(), 12);
  const std::vector<BoardView> views = TakenViews(*scan);
  auto ours = CalibrateMono(views, spec, cv::Size(640, 480), {});
  ASSERT_TRUE(ours.ok()) << ours.status().message();
  Print("webcam, our corners", *ours);
  std::vector<BoardView> theirs;
  for (int i = 0; i < 12; ++i) {
    BoardView v;
    v.name = cv::format("points %d", i);
    v.image_points = ReadPoints(dir / cv::format("calib.image_points.%d.txt", i));
    for (size_t k = 0; k < v.image_points.size(); ++k) v.ids.push_back(static_cast<int>(k));
    ASSERT_EQ(v.image_points.size(), 140u);
    theirs.push_back(v);
  }
  auto from_points = CalibrateMono(theirs, spec, cv::Size(640, 480), {});
  ASSERT_TRUE(from_points.ok()) << from_points.status().message();
  Print("webcam, the set's corners", *from_points);
  Eigen::Matrix3d K;
  K << 608.67179504, 0, 323.12263928, 0, 606.13421375, 231.29247171, 0, 0, 1;
  const CameraModel published =
      *CameraModel::FromK(K, 640, 480, {-0.02191634, -0.14300148, -0.00395124, -0.00044941, 0.19656551});
  const double rms_published = RmsWithCamera(published, views, spec);
  const double rms_ours = RmsWithCamera(ours->camera, views, spec);
  std::printf("webcam: RMS over our corners of all 12 views: published K %.3f px, ours %.3f px\n", rms_published,
              rms_ours);
  EXPECT_LT(rms_ours, rms_published);
  EXPECT_NEAR(ours->camera.fx, from_points->camera.fx, 0.005 * from_points->camera.fx);
  EXPECT_NEAR(ours->camera.fy, from_points->camera.fy, 0.005 * from_points->camera.fy);
  EXPECT_NEAR(ours->camera.cx, from_points->camera.cx, 2.0);
  EXPECT_NEAR(ours->camera.cy, from_points->camera.cy, 2.0);
  EXPECT_NEAR(ours->camera.fx, 608.67179504, 0.04 * 608.67);
  EXPECT_NEAR(ours->camera.fy, 606.13421375, 0.04 * 606.13);
  EXPECT_NEAR(ours->camera.cx, 323.12263928, 8.0);
  EXPECT_NEAR(ours->camera.cy, 231.29247171, 8.0);
}

std::vector<BoardView> UclPointViews(const std::string& side) {
  std::vector<BoardView> views;
  for (int id : {798, 1095, 1338, 1884, 2520, 3083, 3335, 3685, 4848}) {
    BoardView v;
    v.name = std::to_string(id);
    v.image_points = ReadPoints(kData / "ucl-lap-chessboard" / "points" / (side + "-" + std::to_string(id) + ".png.points.txt"));
    for (size_t k = 0; k < v.image_points.size(); ++k) v.ids.push_back(static_cast<int>(k));
    views.push_back(v);
  }
  return views;
}

// The UCL stereo laparoscope (14x10 inner corners, 3 mm, 1920x1080): the reference calibration (SOURCES.md) has
// left fx 2012.19 fy 2017.97, c (944.72, 617.11), 4 distortion terms, and a baseline of 4.818 mm. From the set's
// detected corners of all 9 pairs (from which the reference was made) the solve reproduces it: focal within
// 0.1 %, centre within 1 px, baseline within 0.5 %.
TEST(CameraCalibrationData, UclStereoLaparoscopeFromTheSetsCorners) {
  SKIP_WITHOUT("ucl-lap-chessboard");
  const BoardSpec spec = *ParseBoardSpec("chessboard:14x10:3");
  const std::vector<BoardView> left = UclPointViews("left"), right = UclPointViews("right");
  std::vector<std::pair<BoardView, BoardView>> pairs;
  for (size_t i = 0; i < left.size(); ++i) pairs.emplace_back(left[i], right[i]);
  CameraCalibrationOptions options;
  options.num_dist = 4;  // as the reference
  auto result = CalibrateStereo(left, right, pairs, spec, cv::Size(1920, 1080), options);
  ASSERT_TRUE(result.ok()) << result.status().message();
  Print("ucl left (points)", result->left);
  Print("ucl right (points)", result->right);
  const Eigen::Vector3d& t = result->right_from_left.translation;
  std::printf("ucl stereo (points): T %.3f %.3f %.3f baseline %.4f mm, stereo rms %.3f px, %d/%d pairs\n", t.x(),
              t.y(), t.z(), result->baseline_mm, result->rms_px, result->pairs_used, result->pairs_found);
  EXPECT_NEAR(result->left.camera.fx, 2012.186314, 0.001 * 2012.19);
  EXPECT_NEAR(result->left.camera.fy, 2017.966019, 0.001 * 2017.97);
  EXPECT_NEAR(result->left.camera.cx, 944.7173708, 1.0);
  EXPECT_NEAR(result->left.camera.cy, 617.1093984, 1.0);
  EXPECT_NEAR(result->right.camera.fx, 2037.233928, 0.001 * 2037.23);
  EXPECT_NEAR(result->right.camera.fy, 2052.018948, 0.001 * 2052.02);
  EXPECT_NEAR(result->right.camera.cx, 1051.112809, 1.0);
  EXPECT_NEAR(result->right.camera.cy, 548.0675962, 1.0);
  EXPECT_NEAR(result->baseline_mm, 4.818, 0.005 * 4.818);
  EXPECT_NEAR(t.x(), -4.631, 0.05);
  EXPECT_FALSE(result->Q.empty());
  EXPECT_EQ(result->P2.rows, 3);
}

// The same rig from the 3 image pairs in the set, detected by us. Our corners match the set's own detections
// (mean 0.12 px, held to 0.5 px), but 3 views of a flat board cannot pin a 1920x1080 laparoscope's intrinsics
// down: fx comes out about 5 % low and the baseline about 14 % high (5.5 mm). The 2 % baseline needs more views
// (the 9 pairs above). Held here: focal within 8 %, baseline within 20 %.
TEST(CameraCalibrationData, UclStereoLaparoscopeFromItsThreeImagePairs) {
  SKIP_WITHOUT("ucl-lap-chessboard");
  const BoardSpec spec = *ParseBoardSpec("chessboard:14x10:3");
  const fs::path dir = kData / "ucl-lap-chessboard" / "images";
  std::vector<std::string> lf, rf;
  for (int id : {1095, 2520, 3685}) {
    lf.push_back((dir / ("left-" + std::to_string(id) + ".png")).string());
    rf.push_back((dir / ("right-" + std::to_string(id) + ".png")).string());
  }
  auto ls = ScanBoardImages(lf, "ucl left", spec, {});
  auto rs = ScanBoardImages(rf, "ucl right", spec, {});
  ASSERT_TRUE(ls.ok() && rs.ok());
  ASSERT_EQ(ls->Found(), 3);
  ASSERT_EQ(rs->Found(), 3);
  // Our corners against the set's own detections of pair 1095.
  const std::vector<cv::Point2f> reference = ReadPoints(kData / "ucl-lap-chessboard" / "points" / "left-1095.png.points.txt");
  double sum = 0;
  for (size_t k = 0; k < reference.size(); ++k) sum += cv::norm(ls->frames[0].view.image_points[k] - reference[k]);
  std::printf("ucl left-1095: mean corner distance to the set's detections %.3f px\n", sum / reference.size());
  EXPECT_LT(sum / reference.size(), 0.5);
  std::vector<std::pair<BoardView, BoardView>> pairs;
  for (size_t i = 0; i < 3; ++i) pairs.emplace_back(ls->frames[i].view, rs->frames[i].view);
  CameraCalibrationOptions options;
  options.num_dist = 4;
  auto result = CalibrateStereo(TakenViews(*ls), TakenViews(*rs), pairs, spec, cv::Size(1920, 1080), options);
  ASSERT_TRUE(result.ok()) << result.status().message();
  Print("ucl left (3 images)", result->left);
  Print("ucl right (3 images)", result->right);
  std::printf("ucl stereo (3 images): baseline %.4f mm, stereo rms %.3f px\n", result->baseline_mm, result->rms_px);
  EXPECT_NEAR(result->left.camera.fx, 2012.186314, 0.08 * 2012.19);
  EXPECT_NEAR(result->right.camera.fx, 2037.233928, 0.08 * 2037.23);
  EXPECT_NEAR(result->baseline_mm, 4.818, 0.20 * 4.818);
}

}  // namespace
}  // namespace twinlabel
