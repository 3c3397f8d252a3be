// End-to-end test of the project commands: new, info --json, keyframes import, poses export.
#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "assets/calibration_io.h"
#include "assets/pose_track.h"
#include "assets/twin_io.h"
#include "assets/video_writer.h"
#include "core/mesh_primitives.h"
#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

using testing::CliResult;
using testing::SlurpFile;

class ProjectCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteInputs();
  }

  std::string P(const std::string& name) const { return (dir_ / name).string(); }

  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, dir_); }

  nlohmann::json RunJson(const std::string& args) const {
    const CliResult r = Run(args);
    EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not one JSON document on stdout for " << args << ": " << e.what() << "\n" << r.out;
      return nlohmann::json();
    }
  }

  void WriteInputs() {
    VideoWriterOptions options;
    options.fps = 25.0;
    auto writer = VideoWriter::Open(P("video.mp4"), kWidth, kHeight, options);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int i = 0; i < kFrames; ++i) {
      cv::Mat frame(kHeight, kWidth, CV_8UC3, cv::Scalar(40, 60, 90));
      cv::circle(frame, cv::Point(10 + 2 * i, 24), 6, cv::Scalar(200, 220, 240), -1);
      ASSERT_TRUE((*writer)->Write(frame).ok());
    }
    ASSERT_TRUE((*writer)->Close().ok());
    Calibration calib;
    calib.left = *CameraModel::FromK((Eigen::Matrix3d() << 60, 0, 31.5, 0, 60, 23.5, 0, 0, 1).finished(), kWidth,
                                     kHeight, {-0.05, 0.01, 0, 0, 0});
    ASSERT_TRUE(SaveCalibration(P("calib.yaml"), calib).ok());
    PatientTwin twin;
    twin.name = "test kidney";
    TwinStructure s;
    s.name = "parenchyma";
    s.role = StructureRole::kParenchyma;
    s.mesh = MakeBox(Eigen::Vector3d(40, 60, 30));
    twin.structures.push_back(s);
    auto json = SaveTwin(P("twin"), twin);
    ASSERT_TRUE(json.ok()) << json.status().message();
    twin_json_ = *json;
    // A pose-track with frames 0, 10, 20, 29.
    PoseTrack track;
    track.camera = calib.left;
    track.fps = 25.0;
    std::mt19937 rng(9);
    std::normal_distribution<double> n(0.0, 0.1);
    for (int index : {0, 10, 20, 29}) {
      PoseTrackFrame f;
      f.index = index;
      f.cam_from_twin = Rigid3::Exp((Vector6d() << n(rng), n(rng), 150, n(rng), n(rng), n(rng)).finished());
      track.frames.push_back(f);
    }
    ASSERT_TRUE(WritePoseTrack(P("track.json"), track).ok());
  }

  std::string NewArgs() const {
    return "new " + P("p.twinlabel") + " --video " + P("video.mp4") + " --calib " + P("calib.yaml") + " --twin " +
           twin_json_;
  }

  static constexpr int kWidth = 64, kHeight = 48, kFrames = 30;
  testing::TestDir scratch_{"project_cli"};
  const fs::path& dir_ = scratch_.path();
  std::string twin_json_;
};

TEST_F(ProjectCliTest, NewInfoImportExport) {
  nlohmann::json created = RunJson(NewArgs() + " --patient P7 --side right --author tester --json");
  EXPECT_EQ(created["created"], true);
  EXPECT_EQ(created["sequence"]["frame_count"], kFrames);
  EXPECT_EQ(created["sequence"]["video"], "video.mp4");  // relative to the project

  nlohmann::json info = RunJson("info " + P("p.twinlabel") + " --json");
  EXPECT_EQ(info["kind"], "project");
  EXPECT_EQ(info["author"], "tester");
  ASSERT_EQ(info["sequences"].size(), 1u);
  const nlohmann::json& seq = info["sequences"][0];
  EXPECT_EQ(seq["frame_count"], kFrames);
  EXPECT_EQ(seq["width"], kWidth);
  EXPECT_EQ(seq["height"], kHeight);
  EXPECT_NEAR(seq["fps"].get<double>(), 25.0, 1e-6);
  EXPECT_EQ(seq["patient_id"], "P7");
  EXPECT_EQ(seq["side"], "right");
  EXPECT_EQ(seq["calibration"], "calib.yaml");
  EXPECT_NEAR(seq["K"][0][0].get<double>(), 60.0, 1e-9);
  EXPECT_EQ(seq["keyframes"], 0);
  EXPECT_EQ(seq["tracked_frames"], 0);
  ASSERT_EQ(info["twins"].size(), 1u);
  EXPECT_EQ(info["twins"][0]["structures"][0]["role"], "parenchyma");

  nlohmann::json imported =
      RunJson("keyframes import " + P("p.twinlabel") + " --poses " + P("track.json") + " --frames 0,20 --json");
  EXPECT_EQ(imported["imported"], 2);
  EXPECT_EQ(imported["replaced"], 0);
  imported = RunJson("keyframes import " + P("p.twinlabel") + " --poses " + P("track.json") + " --json");
  EXPECT_EQ(imported["imported"], 4);
  EXPECT_EQ(imported["replaced"], 2);

  // Tracking writes per-frame poses through the library (the track command belongs to another issue).
  {
    auto store = ProjectStore::Open(P("p.twinlabel"));
    ASSERT_TRUE(store.ok()) << store.status().message();
    const int64_t id = info["sequences"][0]["id"].get<int64_t>();
    std::vector<FramePose> poses;
    for (int f = 0; f < kFrames; ++f) {
      FramePose p;
      p.frame = f;
      p.cam_from_twin.translation = Eigen::Vector3d(0, 0, 150 + f);
      p.source = f < 15 ? PoseSource::kTrackedForward : PoseSource::kFused;
      p.quality.inliers = 100 + f;
      p.quality.reprojection_px = 0.5;
      poses.push_back(p);
    }
    ASSERT_TRUE((*store)->WriteFramePoses(id, poses).ok());
  }
  info = RunJson("info " + P("p.twinlabel") + " --json");
  EXPECT_EQ(info["sequences"][0]["keyframes"], 4);
  EXPECT_EQ(info["sequences"][0]["keyframe_frames"], nlohmann::json({0, 10, 20, 29}));
  EXPECT_EQ(info["sequences"][0]["tracked_frames"], kFrames);
  EXPECT_EQ(info["sequences"][0]["poses_by_source"]["fused"], 15);
  EXPECT_EQ(info["totals"]["tracked_frames"], kFrames);

  nlohmann::json exported = RunJson("poses export " + P("p.twinlabel") + " --out " + P("all.json") + " --json");
  EXPECT_EQ(exported["frames"], kFrames);
  auto all = ReadPoseTrack(P("all.json"));
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->frames.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(all->camera.width, kWidth);
  EXPECT_NEAR(all->camera.fx, 60.0, 1e-9);
  EXPECT_EQ(all->frames[10].extra["source"], "imported");  // the keyframe wins
  EXPECT_EQ(all->frames[10].extra["keyframe"], true);
  EXPECT_EQ(all->frames[11].extra["source"], "tracked_forward");
  EXPECT_EQ(all->frames[11].extra["quality"]["inliers"], 111);
  EXPECT_NEAR(all->frames[11].cam_from_twin.translation.z(), 161.0, 1e-9);
  auto original = ReadPoseTrack(P("track.json"));
  EXPECT_TRUE(all->frames[20].cam_from_twin.IsApprox(original->frames[2].cam_from_twin, 1e-9, 1e-9));

  RunJson("poses export " + P("p.twinlabel") + " --out " + P("keys.json") + " --which keyframes --json");
  EXPECT_EQ(ReadPoseTrack(P("keys.json"))->frames.size(), 4u);
  RunJson("poses export " + P("p.twinlabel") + " --out " + P("tracked.json") + " --which tracked --json");
  auto tracked = ReadPoseTrack(P("tracked.json"));
  ASSERT_TRUE(tracked.ok());
  EXPECT_EQ(tracked->frames[10].extra["source"], "tracked_forward");
}

TEST_F(ProjectCliTest, ErrorsAndExitCodes) {
  ASSERT_EQ(Run(NewArgs()).code, 0);
  const std::string project = P("p.twinlabel");
  // The same video twice: the work fails, exit 1, with a message.
  CliResult again = Run(NewArgs());
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.err.find("already has sequence"), std::string::npos) << again.err;
  // Usage errors exit 2.
  EXPECT_EQ(Run("new " + project + " --video " + P("video.mp4")).code, 2);  // --calib and --twin missing
  EXPECT_EQ(Run("poses export " + project + " --out " + P("x.json") + " --which bogus").code, 2);
  EXPECT_EQ(Run("keyframes").code, 2);
  // A frame the track does not hold.
  CliResult missing = Run("keyframes import " + project + " --poses " + P("track.json") + " --frames 0,5");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("5"), std::string::npos) << missing.err;
  // Nothing to export yet.
  EXPECT_EQ(Run("poses export " + project + " --out " + P("x.json")).code, 1);
  EXPECT_FALSE(fs::exists(P("x.json")));
  // A second sequence makes --sequence necessary.
  fs::copy_file(P("video.mp4"), P("video2.mp4"));
  ASSERT_EQ(Run("new " + project + " --video " + P("video2.mp4") + " --calib " + P("calib.yaml") + " --twin " +
                twin_json_)
                .code,
            0);
  CliResult ambiguous = Run("keyframes import " + project + " --poses " + P("track.json"));
  EXPECT_EQ(ambiguous.code, 1);
  EXPECT_NE(ambiguous.err.find("--sequence"), std::string::npos) << ambiguous.err;
  EXPECT_EQ(Run("keyframes import " + project + " --poses " + P("track.json") + " --sequence video2").code, 0);
  nlohmann::json info = RunJson("info " + project + " --json");
  ASSERT_EQ(info["sequences"].size(), 2u);
  EXPECT_EQ(info["twins"].size(), 1u);  // the twin is shared
  EXPECT_EQ(info["sequences"][0]["keyframes"], 0);
  EXPECT_EQ(info["sequences"][1]["keyframes"], 4);
  // A file that is not a project is refused and left alone, by every command.
  const std::string fake = P("fake.twinlabel");
  std::ofstream(fake) << "not a project";
  for (const std::string& args : {"info " + fake + " --json", "keyframes import " + fake + " --poses " + P("track.json"),
                                  "poses export " + fake + " --out " + P("y.json"),
                                  "new " + fake + " --video " + P("video.mp4") + " --calib " + P("calib.yaml") +
                                      " --twin " + twin_json_}) {
    CliResult r = Run(args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_NE(r.err.find("not a twinlabel project"), std::string::npos) << r.err;
  }
  EXPECT_EQ(SlurpFile(fake), "not a project");
  // A failed `new` on a fresh path leaves no half-made project.
  CliResult bad_video = Run("new " + P("q.twinlabel") + " --video " + P("nope.mp4") + " --calib " + P("calib.yaml") +
                            " --twin " + twin_json_);
  EXPECT_EQ(bad_video.code, 1);
  EXPECT_FALSE(fs::exists(P("q.twinlabel")));
}

}  // namespace
}  // namespace twinlabel
