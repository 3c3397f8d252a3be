#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/pose_track.h"
#include "assets/synth_conditions.h"
#include "assets/video_source.h"
#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::testing::CliResult;

// Each test writes its scene into `scratch/NAME` (synth creates the folder itself).
class SynthCli : public ::testing::Test {
 protected:
  std::string OutDir(const std::string& name) const { return scratch_.File(name); }
  CliResult RunTwinlabel(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, scratch_.path()); }
  twinlabel::testing::TestDir scratch_{"synth_cli"};
};

TEST_F(SynthCli, WritesAStereoSceneAndPrintsJson) {
  const std::string dir = OutDir("stereo");
  const CliResult r = RunTwinlabel("synth --out " + dir +
                             " --preset stereo --frames 20 --size 320x256 --fps 30 --seed 9 --gop 10 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["frames"], 20);
  EXPECT_EQ(doc["preset"], "stereo");
  for (const char* file : {"video.mp4", "right.mp4", "calib.yaml", "gt.json", "synth.json", "twin/twin.json"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / file)) << file;
  auto video = twinlabel::VideoSource::Open((fs::path(dir) / "video.mp4").string());
  ASSERT_TRUE(video.ok()) << video.status().message();
  EXPECT_EQ((*video)->info().frame_count, 20);
  EXPECT_NEAR((*video)->info().fps, 30.0, 0.01);
  EXPECT_LE((*video)->info().max_gop, 10);
  auto gt = twinlabel::ReadPoseTrack((fs::path(dir) / "gt.json").string());
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  EXPECT_EQ(gt->frames.size(), 20u);
  EXPECT_NEAR(gt->fps, 30.0, 1e-9);
}

TEST_F(SynthCli, KeyframeEveryMakesAProjectWithGroundTruthKeyframes) {
  const std::string dir = OutDir("project");
  const CliResult r = RunTwinlabel("synth --out " + dir + " --preset occlusion --frames 25 --size 256x192 --keyframe-every 10");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string project = (fs::path(dir) / "project.twinlabel").string();
  auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto sequence = (*store)->FindSequence("");
  ASSERT_TRUE(sequence.ok()) << sequence.status().message();
  EXPECT_EQ(sequence->frame_count, 25);
  EXPECT_EQ(sequence->width, 256);
  auto keyframes = (*store)->ListKeyframes(sequence->id);
  ASSERT_TRUE(keyframes.ok());
  ASSERT_EQ(keyframes->size(), 3u);  // frames 0, 10, 20
  auto gt = twinlabel::ReadPoseTrack((fs::path(dir) / "gt.json").string());
  ASSERT_TRUE(gt.ok());
  for (const auto& k : *keyframes) {
    EXPECT_EQ(k.frame % 10, 0);
    EXPECT_TRUE(k.cam_from_twin.IsApprox(gt->frames[k.frame].cam_from_twin, 1e-9, 1e-6));
  }
  // Running again over the same folder replaces the project.
  EXPECT_EQ(RunTwinlabel("synth --out " + dir + " --frames 12 --size 256x192 --keyframe-every 5").code, 0);
  auto again = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
  ASSERT_TRUE(again.ok());
  auto seq2 = (*again)->FindSequence("");
  ASSERT_TRUE(seq2.ok());
  EXPECT_EQ(seq2->frame_count, 12);
}

TEST_F(SynthCli, DegradedPresetWritesConditionsAndKeyframesOnlyOnVisibleFrames) {
  const std::string dir = OutDir("degraded");
  // 9 s at 10 fps: at least one black gap of the default 0.2 s every 5 s.
  const CliResult r = RunTwinlabel("synth --out " + dir +
                                   " --preset degraded --frames 90 --size 160x128 --fps 10 --keyframe-every 1 --json");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["preset"], "degraded");
  EXPECT_EQ(doc["degradations"].size(), 10u);
  EXPECT_GE(doc["invisible_frames"].get<int>(), 2);
  auto conditions = twinlabel::ReadSynthConditions((fs::path(dir) / "conditions.json").string());
  ASSERT_TRUE(conditions.ok()) << conditions.status().message();
  ASSERT_EQ(conditions->frames.size(), 90u);
  int visible = 0;
  for (const auto& f : conditions->frames) visible += f.visible;
  auto gt = twinlabel::ReadPoseTrack((fs::path(dir) / "gt.json").string());
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  EXPECT_EQ(gt->frames.size(), 90u);
  const nlohmann::json meta = nlohmann::json::parse(twinlabel::testing::SlurpFile(fs::path(dir) / "synth.json"));
  EXPECT_TRUE(meta["distortion"].get<bool>());
  EXPECT_EQ(meta["degradations"]["enabled"].size(), 10u);
  // A keyframe wanted at every frame lands on every visible frame, and on no other.
  auto store = twinlabel::ProjectStore::Open((fs::path(dir) / "project.twinlabel").string(), twinlabel::OpenMode::kReadOnly);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto sequence = (*store)->FindSequence("");
  ASSERT_TRUE(sequence.ok());
  auto keyframes = (*store)->ListKeyframes(sequence->id);
  ASSERT_TRUE(keyframes.ok());
  EXPECT_EQ(static_cast<int>(keyframes->size()), visible);
  for (const auto& k : *keyframes) {
    EXPECT_TRUE(conditions->frames[k.frame].visible) << k.frame;
    EXPECT_TRUE(k.cam_from_twin.IsApprox(gt->frames[k.frame].cam_from_twin, 1e-9, 1e-6));
  }
}

TEST_F(SynthCli, UsageErrorsExitWithTwo) {
  const std::string dir = OutDir("bad");
  EXPECT_EQ(RunTwinlabel("synth --out " + dir + " --size 321x256").code, 2);
  EXPECT_EQ(RunTwinlabel("synth --out " + dir + " --size big").code, 2);
  EXPECT_EQ(RunTwinlabel("synth --out " + dir + " --preset wobbly").code, 2);
  const CliResult bogus = RunTwinlabel("synth --out " + dir + " --degrade smoke,bogus");
  EXPECT_EQ(bogus.code, 2);
  EXPECT_NE(bogus.err.find("unknown degradation 'bogus'"), std::string::npos) << bogus.err;
  EXPECT_EQ(RunTwinlabel("synth --preset smooth").code, 2);  // --out is required
  EXPECT_FALSE(fs::exists(fs::path(dir) / "video.mp4"));
}

}  // namespace
