// Board specs, detection, view selection and the calibration solve on self-made (rendered) boards with a known
// camera: no shared data needed.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "assets/board_detection.h"
#include "assets/calibration_io.h"
#include "assets/camera_calibration.h"
#include "tests/assets/camera_calibration_render.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

CameraModel KnownCamera() {
  Eigen::Matrix3d K;
  K << 600, 0, 322.5, 0, 598, 236.0, 0, 0, 1;
  return *CameraModel::FromK(K, 640, 480, {-0.15, 0.03, 0, 0, 0});
}

struct Rendered {
  std::vector<cv::Mat> images;
  BoardSpec spec;
};

const Rendered& RenderedChessboards() {
  static const Rendered r = [] {
    Rendered out;
    out.spec = *ParseBoardSpec("chessboard:9x6:25");
    const testing::BoardTexture texture = testing::ChessboardTexture(out.spec, 8);
    const testing::BoardRenderer renderer(KnownCamera());
    for (const auto& [R, t] : testing::EightPoses({100, 62.5, 0})) out.images.push_back(renderer.Render(texture, R, t));
    return out;
  }();
  return r;
}

TEST(CalibrationBoardSpec, ParsesBothKindsAndRefusesBadText) {
  auto chess = ParseBoardSpec("chessboard:9x6:25");
  ASSERT_TRUE(chess.ok()) << chess.status().message();
  EXPECT_EQ(chess->type, BoardType::kChessboard);
  EXPECT_EQ(chess->CornerCount(), 54);
  EXPECT_EQ(chess->ToString(), "chessboard:9x6:25");
  EXPECT_FLOAT_EQ(chess->ObjectPoint(10).x, 25.f);
  EXPECT_FLOAT_EQ(chess->ObjectPoint(10).y, 25.f);
  auto charuco = ParseBoardSpec("charuco:11x8:15:11:5x5_100");
  ASSERT_TRUE(charuco.ok()) << charuco.status().message();
  EXPECT_EQ(charuco->dictionary, "DICT_5X5_100");
  EXPECT_EQ(charuco->CornerCount(), 70);
  // Our ids and board points are OpenCV's CharucoBoard chessboard corners.
  auto board = cv::aruco::CharucoBoard::create(11, 8, 15.f, 11.f, cv::aruco::getPredefinedDictionary(charuco->dictionary_id));
  ASSERT_EQ(board->chessboardCorners.size(), 70u);
  for (int id = 0; id < 70; ++id) {
    EXPECT_FLOAT_EQ(charuco->ObjectPoint(id).x, board->chessboardCorners[id].x) << id;
    EXPECT_FLOAT_EQ(charuco->ObjectPoint(id).y, board->chessboardCorners[id].y) << id;
  }
  for (const char* bad : {"", "chessboard", "chessboard:9x6", "chessboard:9*6:25", "chessboard:9x6:-1",
                          "chessboard:1x6:25", "chessboard:9x6:abc", "checker:9x6:25", "charuco:11x8:15:11",
                          "charuco:11x8:15:16:DICT_5X5_100", "charuco:11x8:15:11:DICT_9X9_1",
                          "charuco:20x20:15:11:DICT_4X4_50"}) {
    auto spec = ParseBoardSpec(bad);
    EXPECT_FALSE(spec.ok()) << bad;
    if (!spec.ok()) {
      EXPECT_FALSE(spec.status().message().empty());
    }
  }
}

// A known pinhole camera with distortion sees a rendered chessboard from 8 poses: the solve recovers K within
// 0.5 % (focal) and 1.5 px (principal point), k1 within 0.02, with sub-0.1 px RMS.
TEST(CameraCalibration, RecoversAKnownCameraFromRenderedChessboards) {
  const auto start = std::chrono::steady_clock::now();
  const Rendered& r = RenderedChessboards();
  std::vector<BoardView> views;
  for (size_t i = 0; i < r.images.size(); ++i) {
    BoardView v;
    ASSERT_TRUE(DetectBoard(r.images[i], r.spec, {}, &v)) << "view " << i;
    v.name = "view" + std::to_string(i);
    views.push_back(v);
  }
  auto result = CalibrateMono(views, r.spec, cv::Size(640, 480), {});
  ASSERT_TRUE(result.ok()) << result.status().message();
  const CameraModel truth = KnownCamera();
  const CameraModel& c = result->camera;
  std::printf("synthetic chessboard: fx %.3f fy %.3f cx %.3f cy %.3f k1 %.4f k2 %.4f rms %.4f px, %d/%d views\n",
              c.fx, c.fy, c.cx, c.cy, c.dist[0], c.dist[1], result->rms_px, result->views_used, result->views_found);
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(c.cx, truth.cx, 1.5);
  EXPECT_NEAR(c.cy, truth.cy, 1.5);
  EXPECT_NEAR(c.dist[0], truth.dist[0], 0.02);
  EXPECT_LT(result->rms_px, 0.1);
  EXPECT_EQ(result->views_used, 8);
  for (const ViewQuality& q : result->views) EXPECT_TRUE(q.kept) << q.name << ": " << q.reason;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 20.0);
}

// One view with corners shifted by a few pixels is named as an RMS outlier and left out of the second solve.
TEST(CameraCalibration, DropsAnOutlierViewAndSaysWhy) {
  const Rendered& r = RenderedChessboards();
  std::vector<BoardView> views;
  for (size_t i = 0; i < r.images.size(); ++i) {
    BoardView v;
    ASSERT_TRUE(DetectBoard(r.images[i], r.spec, {}, &v));
    v.name = "view" + std::to_string(i);
    views.push_back(v);
  }
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.f, 3.f);
  for (cv::Point2f& p : views[3].image_points) p += cv::Point2f(noise(rng), noise(rng));
  auto result = CalibrateMono(views, r.spec, cv::Size(640, 480), {});
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->views_used, 7);
  EXPECT_FALSE(result->views[3].kept);
  EXPECT_NE(result->views[3].reason.find("RMS outlier"), std::string::npos) << result->views[3].reason;
  EXPECT_GT(result->views[3].rms_px, result->outlier_threshold_px);
  EXPECT_NEAR(result->camera.fx, KnownCamera().fx, 0.005 * KnownCamera().fx);
  const cv::Mat coverage = DrawCoverage(cv::Size(640, 480), views, result->views);
  EXPECT_EQ(coverage.size(), cv::Size(640, 480));
  // Dropped corners are drawn in red: some pixel is pure-ish red.
  cv::Mat red;
  cv::inRange(coverage, cv::Scalar(0, 0, 200), cv::Scalar(40, 40, 255), red);
  EXPECT_GT(cv::countNonZero(red), 20);
}

TEST(CameraCalibration, TooFewViewsIsAnErrorThatCountsThem) {
  const Rendered& r = RenderedChessboards();
  std::vector<BoardView> views(2);
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(DetectBoard(r.images[i], r.spec, {}, &views[i]));
  auto result = CalibrateMono(views, r.spec, cv::Size(640, 480), {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("only 2 usable views"), std::string::npos) << result.status().message();
}

// The ChArUco path: OpenCV's drawing of a board, rendered from the same poses, gives the same camera.
TEST(CameraCalibration, RecoversAKnownCameraFromRenderedCharucoBoards) {
  const BoardSpec spec = *ParseBoardSpec("charuco:10x7:25:18:DICT_5X5_100");
  const testing::BoardTexture texture = testing::CharucoTexture(spec, 8);
  const testing::BoardRenderer renderer(KnownCamera());
  std::vector<BoardView> views;
  int i = 0;
  for (const auto& [R, t] : testing::EightPoses({125, 87.5, 0})) {
    BoardView v;
    const cv::Mat image = renderer.Render(texture, R, t);
    ASSERT_TRUE(DetectBoard(image, spec, {}, &v)) << "view " << i;
    EXPECT_GE(v.ids.size(), 40u) << "view " << i;
    v.name = "view" + std::to_string(i++);
    views.push_back(v);
  }
  auto result = CalibrateMono(views, spec, cv::Size(640, 480), {});
  ASSERT_TRUE(result.ok()) << result.status().message();
  const CameraModel& c = result->camera;
  std::printf("synthetic charuco: fx %.3f fy %.3f cx %.3f cy %.3f k1 %.4f rms %.4f px\n", c.fx, c.fy, c.cx, c.cy,
              c.dist[0], result->rms_px);
  EXPECT_NEAR(c.fx, KnownCamera().fx, 0.005 * KnownCamera().fx);
  EXPECT_NEAR(c.fy, KnownCamera().fy, 0.005 * KnownCamera().fy);
  EXPECT_NEAR(c.cx, KnownCamera().cx, 1.5);
  EXPECT_NEAR(c.cy, KnownCamera().cy, 1.5);
  EXPECT_LT(result->rms_px, 0.2);
}

// Video-style selection: a blurred copy and a repeat of the previous view are skipped with their reasons.
TEST(CameraCalibration, SelectionSkipsBlurredFramesAndNearDuplicates) {
  const Rendered& r = RenderedChessboards();
  BoardScan scan;
  scan.is_video = true;
  scan.width = 640;
  scan.height = 480;
  scan.spec = r.spec;
  auto add = [&](const cv::Mat& image, const std::string& name) {
    ScannedFrame f;
    f.name = name;
    f.view.name = name;
    f.found = DetectBoard(image, r.spec, {}, &f.view);
    scan.frames.push_back(f);
  };
  cv::Mat blurred;
  cv::GaussianBlur(r.images[2], blurred, cv::Size(0, 0), 2.5);
  add(r.images[0], "frame 0");
  add(r.images[0], "frame 1");  // the same view again
  add(r.images[1], "frame 2");
  add(blurred, "frame 3");
  add(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), "frame 4");
  add(r.images[3], "frame 5");
  add(r.images[4], "frame 6");
  ASSERT_TRUE(scan.frames[3].found) << "the blurred board should still be found";
  const std::vector<ViewChoice> choice = SelectViews(scan, {});
  ASSERT_EQ(choice.size(), 7u);
  EXPECT_TRUE(choice[0].taken);
  EXPECT_FALSE(choice[1].taken);
  EXPECT_NE(choice[1].reason.find("near-duplicate of frame 0"), std::string::npos) << choice[1].reason;
  EXPECT_TRUE(choice[2].taken);
  EXPECT_FALSE(choice[3].taken);
  EXPECT_NE(choice[3].reason.find("blurred"), std::string::npos) << choice[3].reason;
  EXPECT_FALSE(choice[4].taken);
  EXPECT_EQ(choice[4].reason, "no board found");
  EXPECT_TRUE(choice[5].taken);
  EXPECT_TRUE(choice[6].taken);
  // A folder of images is taken as given: no blur or duplicate test.
  scan.is_video = false;
  const std::vector<ViewChoice> folder = SelectViews(scan, {});
  EXPECT_TRUE(folder[1].taken);
  EXPECT_TRUE(folder[3].taken);
}

// The written YAML is read back by our reader with the same camera, and holds the quality figures.
TEST(CameraCalibration, WrittenYamlReadsBackAndIsWrittenAtomically) {
  const Rendered& r = RenderedChessboards();
  std::vector<BoardView> views;
  for (size_t i = 0; i < r.images.size(); ++i) {
    BoardView v;
    ASSERT_TRUE(DetectBoard(r.images[i], r.spec, {}, &v));
    v.name = "frame " + std::to_string(i);
    views.push_back(v);
  }
  auto result = CalibrateMono(views, r.spec, cv::Size(640, 480), {});
  ASSERT_TRUE(result.ok());
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_calib_yaml_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "calib.yaml").string();
  ASSERT_TRUE(WriteMonoCalibration(path, *result, r.spec).ok());
  auto back = LoadCalibration(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_DOUBLE_EQ(back->left.fx, result->camera.fx);
  EXPECT_DOUBLE_EQ(back->left.cy, result->camera.cy);
  EXPECT_EQ(back->left.num_dist, 5);
  EXPECT_EQ(back->left.width, 640);
  cv::FileStorage fs(path, cv::FileStorage::READ);
  EXPECT_NEAR(static_cast<double>(fs["rms_px"]), result->rms_px, 1e-9);
  EXPECT_EQ(fs["view_names"].size(), 8u);
  EXPECT_EQ(static_cast<std::string>(fs["view_names"][1]), "frame 1");
  EXPECT_EQ(static_cast<std::string>(fs["board"]), "chessboard:9x6:25");
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
  // A folder that does not exist: an error, nothing written.
  EXPECT_FALSE(WriteMonoCalibration((dir / "missing" / "c.yaml").string(), *result, r.spec).ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace twinlabel
