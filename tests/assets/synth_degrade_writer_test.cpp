#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "assets/pose_track.h"
#include "assets/synth_conditions.h"
#include "assets/synth_writer.h"
#include "assets/video_source.h"
#include "tests/temp_cleanup.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("twinlabel_synthdeg_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  testing::RemoveAtExit(dir);
  return dir.string();
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// 3 s at 30 fps with every degradation at short periods, so that each happens in a short clip.
SynthSceneOptions Hostile(int frames) {
  SynthSceneOptions o;
  o.num_frames = frames;
  o.width = 160;
  o.height = 128;
  o.fps = 30;
  o.seed = 4;
  o.distortion = true;
  SynthDegradeOptions& d = o.degrade;
  d.enabled = kAllSynthDegradations;
  d.black_every_s = 1.0, d.black_s = 0.1;
  d.blank_every_s = 1.5, d.blank_s = 0.2;
  d.smoke_every_s = 1.5, d.smoke_min_s = 0.5, d.smoke_max_s = 1.0;
  d.blur_every_s = 1.0, d.blur_min_s = 0.1, d.blur_max_s = 0.3;
  d.exposure_every_s = 1.5, d.exposure_min_s = 0.3, d.exposure_max_s = 1.0;
  d.duplicates_per_s = 2.0;
  d.leave_every_s = 3.0, d.leave_ramp_s = 0.3, d.leave_min_s = 0.4, d.leave_max_s = 0.6;
  return o;
}

TEST(SynthDegradedWriter, ConditionsTellWhatEachFrameShowsAndPosesStayExact) {
  const SynthSceneOptions options = Hostile(90);
  const SynthScene scene = MakeSynthScene(options);
  SynthSceneOptions clean_options = options;
  clean_options.degrade.enabled = 0;
  const SynthScene clean = MakeSynthScene(clean_options);
  const std::string dir = TempDir("hostile");
  StatusOr<SynthWriteResult> result = WriteSynthScene(dir, scene);
  ASSERT_TRUE(result.ok()) << result.status().message();

  StatusOr<SynthConditions> read = ReadSynthConditions(result->conditions_path);
  ASSERT_TRUE(read.ok()) << read.status().message();
  const SynthConditions& c = *read;
  ASSERT_EQ(c.frames.size(), 90u);
  EXPECT_EQ(c.width, 160);
  EXPECT_EQ(c.overlay.size(), 4u);
  EXPECT_EQ(c.degradations.size(), 10u);
  StatusOr<PoseTrack> gt = ReadPoseTrack(result->ground_truth_path);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  ASSERT_EQ(gt->frames.size(), 90u);

  int black = 0, out_of_view = 0, duplicates = 0, visible = 0;
  for (int i = 0; i < 90; ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    const SynthFrameConditions& f = c.frames[i];
    const SynthFrameDegrade& d = scene.schedule.frames[i];
    EXPECT_EQ(f.index, i);
    EXPECT_EQ(gt->frames[i].extra.value("visible", !f.visible), f.visible);
    visible += f.visible;
    if (f.Has("black") || f.Has("blank")) { EXPECT_FALSE(f.visible); }
    if (f.smoke_density >= c.dense_smoke) { EXPECT_FALSE(f.visible); }
    if (f.twin_fraction < c.min_visible_fraction) { EXPECT_FALSE(f.visible); }
    black += f.Has("black");
    // Ground truth: the pose of the scene frame shown; the clean scene's, turned by the excursion.
    const int shown = d.duplicate ? i - 1 : i;
    EXPECT_EQ(f.shown_frame, shown);
    const SynthFrameDegrade& ds = scene.schedule.frames[shown];
    Rigid3 expected = clean.frames[shown].cam_from_twin;
    if (ds.pan_rad != 0)
      expected = Rigid3(Eigen::AngleAxisd(ds.pan_rad, Eigen::Vector3d(ds.pan_axis.x(), ds.pan_axis.y(), 0).normalized())
                            .toRotationMatrix(),
                        Eigen::Vector3d::Zero()) * expected;
    EXPECT_TRUE(gt->frames[i].cam_from_twin.IsApprox(expected, 1e-9, 1e-9));
    if (ds.pan_rad == 0) { EXPECT_TRUE(gt->frames[i].cam_from_twin.IsApprox(clean.frames[shown].cam_from_twin, 1e-12, 1e-12)); }
    if (d.duplicate) {
      ++duplicates;
      EXPECT_EQ(f.duplicate_of, i - 1);
      EXPECT_TRUE(f.Has("duplicates"));
      EXPECT_EQ(gt->frames[i].extra.value("duplicate_of", -1), i - 1);
    } else {
      EXPECT_EQ(f.duplicate_of, -1);
    }
    // Away at the full excursion angle: the organ is out of the image.
    if (std::abs(ds.pan_rad) >= options.degrade.leave_angle_rad - 1e-9) {
      ++out_of_view;
      EXPECT_LT(f.twin_fraction, 0.002);
      EXPECT_FALSE(f.visible);
      EXPECT_TRUE(f.Has("out-of-view") && f.Has("leave-view"));
    }
  }
  EXPECT_GE(black, 3);
  EXPECT_GE(out_of_view, 8);
  EXPECT_GE(duplicates, 1);
  EXPECT_GE(visible, 20);

  // The decoded video: a duplicated frame repeats the previous decoded frame; black frames are black apart
  // from the overlay.
  StatusOr<std::unique_ptr<VideoSource>> video = VideoSource::Open(result->video_path);
  ASSERT_TRUE(video.ok()) << video.status().message();
  EXPECT_EQ((*video)->info().frame_count, 90);
  cv::Mat previous;
  for (int i = 0; i < 90; ++i) {
    StatusOr<cv::Mat> frame = (*video)->Frame(i);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    if (c.frames[i].duplicate_of >= 0) {
      ASSERT_FALSE(previous.empty());
      EXPECT_LT(cv::norm(*frame, previous, cv::NORM_L1) / frame->total(), 1.0) << i;
    }
    if (c.frames[i].Has("black")) { EXPECT_LT(cv::mean((*frame)(cv::Rect(20, 30, 120, 68)))[1], 8.0) << i; }
    previous = frame->clone();
  }
  const nlohmann::json meta = nlohmann::json::parse(ReadBytes(result->metadata_path));
  ASSERT_TRUE(meta.contains("degradations"));
  EXPECT_EQ(meta["degradations"]["enabled"].size(), 10u);
  EXPECT_GT(meta["degradations"]["events"].size(), 10u);
}

TEST(SynthDegradedWriter, IdenticalFilesWhateverTheThreadCount) {
  SynthSceneOptions o = Hostile(24);
  o.preset = SynthPreset::kStereo;
  const std::string a = TempDir("det_a"), b = TempDir("det_b");
  SynthWriteOptions w;
  w.threads = 3;
  ASSERT_TRUE(WriteSynthScene(a, MakeSynthScene(o), w).ok());
  w.threads = 1;
  ASSERT_TRUE(WriteSynthScene(b, MakeSynthScene(o), w).ok());
  for (const char* file : {"video.mp4", "right.mp4", "gt.json", "conditions.json", "synth.json"}) {
    SCOPED_TRACE(file);
    const std::string bytes = ReadBytes((fs::path(a) / file).string());
    EXPECT_FALSE(bytes.empty());
    EXPECT_TRUE(bytes == ReadBytes((fs::path(b) / file).string()));
  }
}

TEST(SynthDegradedWriter, ACleanSceneWritesAllVisibleConditionsAndAPlainGroundTruth) {
  SynthSceneOptions o;
  o.num_frames = 6;
  o.width = 160;
  o.height = 128;
  const std::string dir = TempDir("clean");
  StatusOr<SynthWriteResult> result = WriteSynthScene(dir, MakeSynthScene(o));
  ASSERT_TRUE(result.ok()) << result.status().message();
  StatusOr<SynthConditions> c = ReadSynthConditions(result->conditions_path);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->frames.size(), 6u);
  for (const auto& f : c->frames) {
    EXPECT_TRUE(f.visible);
    EXPECT_TRUE(f.conditions.empty());
    EXPECT_GT(f.twin_fraction, 0.05);
  }
  StatusOr<PoseTrack> gt = ReadPoseTrack(result->ground_truth_path);
  ASSERT_TRUE(gt.ok());
  EXPECT_FALSE(gt->frames[0].extra.contains("visible"));  // gt.json of clean scenes is as before
  EXPECT_FALSE(nlohmann::json::parse(ReadBytes(result->metadata_path)).contains("degradations"));
  EXPECT_FALSE(ReadSynthConditions(result->ground_truth_path).ok());  // not a conditions file
}

}  // namespace
}  // namespace twinlabel
