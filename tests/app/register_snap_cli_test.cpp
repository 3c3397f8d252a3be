// `twinlabel register snap` on synthetic projects from a 5 mm / 5 deg offset pose (mono and stereo), `twinlabel new
// --right-video` / `synth --preset stereo` attaching the right view, and `register stereo` end to end on a
// row-interlaced video made from the stereo scene.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/pose_track.h"
#include "assets/twin_io.h"
#include "assets/video_source.h"
#include "assets/video_writer.h"
#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"
#include "tracking/registration_metrics.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::Rigid3;
using twinlabel::testing::CliResult;

class RegisterSnapCli : public ::testing::Test {
 protected:
  CliResult Run(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, scratch_.path()); }
  std::string File(const std::string& name) const { return scratch_.File(name); }

  // A scene (`scene` = synth options) and init.json 5 mm / 5 deg off the truth of `frame`.
  void MakeScene(const std::string& scene, int frame) {
    const CliResult s = Run("synth --out " + File("scene") + " " + scene);
    ASSERT_EQ(s.code, 0) << s.err;
    auto gt = twinlabel::ReadPoseTrack(File("scene/gt.json"));
    ASSERT_TRUE(gt.ok()) << gt.status().message();
    truth_ = gt->frames.at(static_cast<size_t>(frame)).cam_from_twin;
    const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * M_PI / 180, Eigen::Vector3d(0, 1, 1).normalized())),
                       Eigen::Vector3d(0, -3, 4));
    init_ = truth_ * delta;
    std::ofstream(File("init.json")) << PoseDoc(init_).dump();
    auto twin = twinlabel::LoadTwin(File("scene/twin/twin.json"));
    ASSERT_TRUE(twin.ok());
    kidney_ = twin->structures.at(static_cast<size_t>(twin->FindRole(twinlabel::StructureRole::kParenchyma))).mesh;
  }
  static nlohmann::json PoseDoc(const Rigid3& p) {
    const auto R = p.RotationRowMajor();
    return {{"R", std::vector<double>(R.begin(), R.end())},
            {"t", {p.translation.x(), p.translation.y(), p.translation.z()}}};
  }
  static Rigid3 PoseOf(const nlohmann::json& doc) {
    std::array<double, 9> R{};
    for (int i = 0; i < 9; ++i) R[static_cast<size_t>(i)] = doc["R"][static_cast<size_t>(i)].get<double>();
    return Rigid3::FromRowMajor(R, Eigen::Vector3d(doc["t"][0], doc["t"][1], doc["t"][2]));
  }

  twinlabel::testing::TestDir scratch_{"register_snap_cli"};
  Rigid3 truth_, init_;
  twinlabel::TriangleMesh kidney_;
};

TEST_F(RegisterSnapCli, ConvergesFromA5mm5degOffsetAndWritesTheKeyframe) {
  // The scene and frame of tracking/contour_snap_test (seed 5, default size; frame 20, one of its offsets).
  MakeScene("--preset smooth --frames 40 --seed 5 --keyframe-every 40", 20);  // one keyframe, at 0
  const std::string project = File("scene/project.twinlabel");
  CliResult r = Run("register snap " + project + " --frame 20 --init " + File("init.json") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc = nlohmann::json::parse(r.out);
  const double before = twinlabel::MeanVertexError(kidney_, init_, truth_);
  const double after = twinlabel::MeanVertexError(kidney_, PoseOf(doc), truth_);
  std::printf("[ register snap cli ] mean vertex error %.2f -> %.2f mm, edge RMS %.2f -> %.2f px, %d rounds, %.0f ms\n",
              before, after, doc["rms_before_px"].get<double>(), doc["rms_px"].get<double>(), doc["rounds"].get<int>(),
              doc["time_ms"].get<double>());
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 0.45 * before);
  EXPECT_LT(doc["rms_px"].get<double>(), doc["rms_before_px"].get<double>());
  EXPECT_EQ(doc["start"], "init");
  EXPECT_EQ(doc["written"], false);
  // The rotation's conditioning: a positive spread about a unit axis.
  EXPECT_GT(doc["weakest_rotation_sigma_deg"].get<double>(), 0.0);
  const auto axis = doc["weakest_rotation_axis"].get<std::vector<double>>();
  ASSERT_EQ(axis.size(), 3u);
  EXPECT_NEAR(std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]), 1.0, 1e-9);
  EXPECT_GT(doc["edge_misfit"].get<double>(), 0.0);
  {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    ASSERT_TRUE(store.ok());
    auto k = (*store)->GetKeyframe(1, 20);
    ASSERT_TRUE(k.ok());
    EXPECT_FALSE(k->has_value());  // nothing written without --write
  }
  r = Run("register snap " + project + " --frame 20 --init " + File("init.json") + " --write --json");
  ASSERT_EQ(r.code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
  ASSERT_TRUE(store.ok());
  auto k = (*store)->GetKeyframe(1, 20);
  ASSERT_TRUE(k.ok() && k->has_value());
  EXPECT_LT(twinlabel::TranslationDistance((*k)->cam_from_twin, PoseOf(doc)), 1e-6);
  EXPECT_EQ((*k)->source, twinlabel::PoseSource::kManual);
  // From the frame's own keyframe (the GT at frame 0) it stays put.
  r = Run("register snap " + project + " --frame 0 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["start"], "keyframe");
  EXPECT_LT(doc["moved_mm"].get<double>(), 2.0);
}

TEST_F(RegisterSnapCli, RefusesBadFramesMissingStartsAndStereoOnMono) {
  MakeScene("--preset smooth --frames 12 --size 320x256 --seed 4 --keyframe-every 6", 3);
  const std::string project = File("scene/project.twinlabel");
  CliResult r = Run("register snap " + project + " --frame 99");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("outside"), std::string::npos) << r.err;
  r = Run("register snap " + project + " --frame 3");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--init"), std::string::npos) << r.err;
  r = Run("register snap " + project + " --frame 6 --stereo");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("right view"), std::string::npos) << r.err;
  r = Run("register snap " + project);
  EXPECT_EQ(r.code, 2);
}

TEST_F(RegisterSnapCli, StereoProjectsHoldTheRightViewAndSnapWithBothViews) {
  MakeScene("--preset stereo --frames 40 --seed 5 --keyframe-every 10", 30);
  const std::string project = File("scene/project.twinlabel");
  CliResult r = Run("register snap " + project + " --frame 30 --stereo --init " + File("init.json") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc = nlohmann::json::parse(r.out);
  const double before = twinlabel::MeanVertexError(kidney_, init_, truth_);
  const double after = twinlabel::MeanVertexError(kidney_, PoseOf(doc), truth_);
  std::printf("[ register snap cli stereo ] mean vertex error %.2f -> %.2f mm, %d/%d matched in both views\n", before,
              after, doc["matched"].get<int>(), doc["sampled"].get<int>());
  EXPECT_EQ(doc["views"], 2);
  EXPECT_LT(after, 0.45 * before);

  // `new --right-video`: a second project on the same files; refused (and not created) with a mono calibration.
  r = Run("new " + File("p2.twinlabel") + " --video " + File("scene/video.mp4") + " --calib " +
          File("scene/calib.yaml") + " --twin " + File("scene/twin/twin.json") + " --right-video " +
          File("scene/right.mp4") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["stereo"]["right_video_path"], "scene/right.mp4");
  EXPECT_EQ(doc["stereo"]["layout"], "two-files");
  {
    cv::FileStorage in(File("scene/calib.yaml"), cv::FileStorage::READ);
    cv::FileStorage out(File("mono.yaml"), cv::FileStorage::WRITE);
    cv::Mat K, D;
    in["camera_matrix"] >> K;
    in["distortion_coefficients"] >> D;
    out << "camera_matrix" << K << "distortion_coefficients" << D << "image_width" << static_cast<int>(in["image_width"].real())
        << "image_height" << static_cast<int>(in["image_height"].real());
  }
  r = Run("new " + File("p3.twinlabel") + " --video " + File("scene/video.mp4") + " --calib " + File("mono.yaml") +
          " --twin " + File("scene/twin/twin.json") + " --right-video " + File("scene/right.mp4"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("mono calibration"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(File("p3.twinlabel")));
  r = Run("new " + File("p4.twinlabel") + " --video " + File("scene/video.mp4") + " --calib " + File("mono.yaml") +
          " --twin " + File("scene/twin/twin.json") + " --stereo-calib " + File("scene/calib.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(File("p4.twinlabel")));
}

// Row-interlaced stereo (even rows left, odd rows right) in one video: `register stereo --layout interlaced`.
TEST_F(RegisterSnapCli, RegisterStereoOnARowInterlacedVideo) {
  MakeScene("--preset stereo --frames 12 --size 640x512 --seed 4", 6);
  auto left = twinlabel::VideoSource::Open(File("scene/video.mp4"), {});
  auto right = twinlabel::VideoSource::Open(File("scene/right.mp4"), {});
  ASSERT_TRUE(left.ok() && right.ok());
  twinlabel::VideoWriterOptions wo;
  wo.crf = 0;  // lossless luma: the fields differ row by row
  auto writer = twinlabel::VideoWriter::Open(File("interlaced.mp4"), 640, 1024, wo);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  for (int64_t f = 0; f < 8; ++f) {
    auto l = (*left)->Frame(f);
    auto r = (*right)->Frame(f);
    ASSERT_TRUE(l.ok() && r.ok());
    cv::Mat packed(1024, 640, CV_8UC3);
    for (int y = 0; y < 512; ++y) {
      l->row(y).copyTo(packed.row(2 * y));
      r->row(y).copyTo(packed.row(2 * y + 1));
    }
    ASSERT_TRUE((*writer)->Write(packed).ok());
  }
  ASSERT_TRUE((*writer)->Close().ok());
  const CliResult r = Run("register stereo --left " + File("interlaced.mp4") + " --layout interlaced --frame 6 --calib " +
                          File("scene/calib.yaml") + " --twin " + File("scene/twin/twin.json") + " --init " +
                          File("init.json") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  const Rigid3 pose = PoseOf(doc);
  const double before = twinlabel::MeanVertexError(kidney_, init_, truth_);
  const double after = twinlabel::MeanVertexError(kidney_, pose, truth_);
  std::printf("[ register stereo interlaced ] %d points, mean vertex error %.2f -> %.2f mm, translation %.2f mm\n",
              doc["points"].get<int>(), before, after, twinlabel::TranslationDistance(pose, truth_));
  EXPECT_GT(doc["points"].get<int>(), 5000);
  EXPECT_LT(after, 2.0);
  EXPECT_LT(twinlabel::TranslationDistance(pose, truth_), 2.0);
}

}  // namespace
