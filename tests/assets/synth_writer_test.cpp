#include "assets/synth_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "assets/calibration_io.h"
#include "assets/pose_track.h"
#include "assets/twin_io.h"
#include "assets/video_source.h"
#include "core/rasterizer.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("twinlabel_synth_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir.string();
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

SynthSceneOptions SmallScene(SynthPreset preset) {
  SynthSceneOptions o;
  o.preset = preset;
  o.num_frames = 30;
  o.width = 320;
  o.height = 256;
  o.seed = 5;
  return o;
}

TEST(SynthSequence, FramesArriveInOrderWithSeveralThreads) {
  const SynthScene scene = MakeSynthScene(SmallScene(SynthPreset::kSmooth));
  std::vector<int> order;
  cv::Mat frame7_threads;
  ASSERT_TRUE(RenderSynthSequence(scene, {}, 3, [&](int i, const SynthFrame& left, const SynthFrame* right) {
    order.push_back(i);
    EXPECT_EQ(right, nullptr);
    if (i == 7) frame7_threads = left.bgr.clone();
    return Status::Ok();
  }).ok());
  ASSERT_EQ(order.size(), 30u);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(order[i], i);
  SynthRenderer single(scene);
  EXPECT_EQ(cv::norm(single.Render(7).bgr, frame7_threads, cv::NORM_INF), 0.0);
  // A consumer error stops the sequence and comes back.
  int calls = 0;
  const Status stopped = RenderSynthSequence(scene, {}, 2, [&](int i, const SynthFrame&, const SynthFrame*) {
    ++calls;
    return i == 3 ? Status::Error("disk full") : Status::Ok();
  });
  EXPECT_FALSE(stopped.ok());
  EXPECT_EQ(stopped.message(), "disk full");
  EXPECT_EQ(calls, 4);
}

TEST(SynthWriter, WritesEveryOutputAndTheVideoMatchesTheGroundTruth) {
  const std::string dir = TempDir("mono");
  const SynthScene scene = MakeSynthScene(SmallScene(SynthPreset::kSmooth));
  StatusOr<SynthWriteResult> result = WriteSynthScene(dir, scene);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->frames, 30);
  EXPECT_TRUE(result->right_video_path.empty());
  EXPECT_GT(result->min_twin_fraction, 0.05);

  // Ground truth: every frame, the scene's poses.
  StatusOr<PoseTrack> gt = ReadPoseTrack(result->ground_truth_path);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  ASSERT_EQ(gt->frames.size(), 30u);
  for (int i = 0; i < 30; ++i) {
    EXPECT_EQ(gt->frames[i].index, i);
    EXPECT_TRUE(gt->frames[i].cam_from_twin.IsApprox(scene.frames[i].cam_from_twin, 1e-9, 1e-9));
  }
  EXPECT_NEAR(gt->camera.fx, scene.camera.fx, 1e-9);
  EXPECT_EQ(gt->camera.width, 320);

  StatusOr<Calibration> calib = LoadCalibration(result->calibration_path);
  ASSERT_TRUE(calib.ok()) << calib.status().message();
  EXPECT_NEAR(calib->left.cx, scene.camera.cx, 1e-9);
  EXPECT_FALSE(calib->IsStereo());

  StatusOr<PatientTwin> twin = LoadTwin(result->twin_path);
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  ASSERT_EQ(twin->structures.size(), scene.kidney.twin.structures.size());
  EXPECT_EQ(twin->NumFaces(), scene.kidney.twin.NumFaces());

  // The video decodes to the promised frame count, and the organ (drawn from the saved twin with the saved
  // ground truth) is consistently redder and darker than the cavity around it.
  StatusOr<std::unique_ptr<VideoSource>> video = VideoSource::Open(result->video_path);
  ASSERT_TRUE(video.ok()) << video.status().message();
  EXPECT_EQ((*video)->info().frame_count, 30);
  EXPECT_EQ((*video)->info().width, 320);
  EXPECT_EQ((*video)->info().height, 256);
  for (int index : {0, 13, 29}) {
    StatusOr<cv::Mat> frame = (*video)->Frame(index);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    const RasterImage mask = Rasterize(gt->camera, gt->frames[index].cam_from_twin, *twin);
    double organ = 0, around = 0;
    int organ_n = 0, around_n = 0;
    for (int y = 0; y < frame->rows; ++y)
      for (int x = 0; x < frame->cols; ++x) {
        const cv::Vec3b c = frame->at<cv::Vec3b>(y, x);
        const double green_over_red = (c[1] + 1.0) / (c[2] + 1.0);
        if (mask.Covered(x, y)) organ += green_over_red, ++organ_n;
        else around += green_over_red, ++around_n;
      }
    ASSERT_GT(organ_n, 1000);
    EXPECT_LT(organ / organ_n, around / around_n - 0.15) << "frame " << index;
  }

  nlohmann::json meta = nlohmann::json::parse(ReadBytes(result->metadata_path));
  EXPECT_EQ(meta["preset"], "smooth");
  EXPECT_EQ(meta["frames"], 30);
}

TEST(SynthWriter, SameSeedGivesIdenticalFiles) {
  SynthSceneOptions o = SmallScene(SynthPreset::kStereo);
  o.num_frames = 12;
  o.breathing = true;
  const std::string a = TempDir("det_a"), b = TempDir("det_b");
  SynthWriteOptions w;
  w.gop = 5;
  ASSERT_TRUE(WriteSynthScene(a, MakeSynthScene(o), w).ok());
  w.threads = 1;  // thread count must not matter either
  ASSERT_TRUE(WriteSynthScene(b, MakeSynthScene(o), w).ok());
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    SCOPED_TRACE(rel.string());
    ASSERT_TRUE(fs::exists(fs::path(b) / rel));
    EXPECT_TRUE(ReadBytes(entry.path().string()) == ReadBytes((fs::path(b) / rel).string()));
    ++compared;
  }
  EXPECT_GE(compared, 11);  // video, right, calib, gt, synth.json, twin.json and six PLYs
  StatusOr<Calibration> calib = LoadCalibration((fs::path(a) / "calib.yaml").string());
  ASSERT_TRUE(calib.ok()) << calib.status().message();
  ASSERT_TRUE(calib->IsStereo());
  EXPECT_NEAR(calib->right_from_left->translation.x(), -4.5, 1e-9);
  StatusOr<std::unique_ptr<VideoSource>> right = VideoSource::Open((fs::path(a) / "right.mp4").string());
  ASSERT_TRUE(right.ok()) << right.status().message();
  EXPECT_EQ((*right)->info().frame_count, 12);
  EXPECT_LE((*right)->info().max_gop, 5);
}

}  // namespace
}  // namespace twinlabel
