#include "assets/pose_track.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

namespace twinlabel {
namespace {

nlohmann::json MinimalDoc() {
  return nlohmann::json::parse(R"({
    "K": [[500, 0, 320], [0, 510, 256], [0, 0, 1]], "width": 640, "height": 512, "fps": 60.0,
    "units": "mm", "convention": "OpenCV camera; X_cam = R * X_model + t",
    "frames": [{"index": 0, "R": [1,0,0, 0,1,0, 0,0,1], "t": [1, 2, 100]},
               {"index": 5, "R": [0,-1,0, 1,0,0, 0,0,1], "t": [0, 0, 80], "source": "manual",
                "quality": {"inliers": 42}}]})");
}

TEST(PoseTrack, ParsesConventionExample) {
  StatusOr<PoseTrack> track = ParsePoseTrack(MinimalDoc());
  ASSERT_TRUE(track.ok()) << track.status().message();
  EXPECT_EQ(track->camera.width, 640);
  EXPECT_EQ(track->camera.height, 512);
  EXPECT_DOUBLE_EQ(track->camera.fx, 500);
  EXPECT_DOUBLE_EQ(track->camera.fy, 510);
  EXPECT_DOUBLE_EQ(track->camera.cy, 256);
  EXPECT_FALSE(track->camera.HasDistortion());
  EXPECT_DOUBLE_EQ(track->fps, 60.0);
  ASSERT_EQ(track->frames.size(), 2u);
  EXPECT_EQ(track->frames[1].index, 5);
  // R row-major: a 90 degree rotation about z maps x to y.
  const Eigen::Vector3d p = track->frames[1].cam_from_twin * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR((p - Eigen::Vector3d(0, 1, 80)).norm(), 0.0, 1e-12);
  EXPECT_EQ(track->frames[1].extra["source"], "manual");
  EXPECT_EQ(track->frames[1].extra["quality"]["inliers"], 42);
  EXPECT_TRUE(track->frames[0].extra.empty());
}

TEST(PoseTrack, RoundTripsThroughFileWithDistortionAndExtras) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  PoseTrack track;
  track.camera = *CameraModel::FromK((Eigen::Matrix3d() << 800, 0, 319.5, 0, 790, 239.5, 0, 0, 1).finished(), 640,
                                     480, {-0.2, 0.05, 0.001, -0.002, 0.01});
  track.fps = 29.97;
  for (int i = 0; i < 50; ++i) {
    PoseTrackFrame f;
    f.index = i * 3;
    f.cam_from_twin = Rigid3::Exp((Vector6d() << 10 * n(rng), 10 * n(rng), 100 + n(rng), n(rng), n(rng), n(rng)).finished());
    f.extra["source"] = "tracked_forward";
    f.extra["my_key"] = {{"a", i}};
    track.frames.push_back(f);
  }
  const std::string path = (std::filesystem::temp_directory_path() / ("twinlabel_pose_track_rt_" + std::to_string(::getpid()) + ".json")).string();
  ASSERT_TRUE(WritePoseTrack(path, track).ok());
  StatusOr<PoseTrack> back = ReadPoseTrack(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->frames.size(), track.frames.size());
  EXPECT_EQ(back->camera.num_dist, 5);
  EXPECT_NEAR(back->camera.dist[0], -0.2, 1e-15);
  EXPECT_NEAR(back->fps, 29.97, 1e-12);
  for (size_t i = 0; i < track.frames.size(); ++i) {
    EXPECT_EQ(back->frames[i].index, track.frames[i].index);
    EXPECT_TRUE(back->frames[i].cam_from_twin.IsApprox(track.frames[i].cam_from_twin, 1e-12, 1e-9));
    EXPECT_EQ(back->frames[i].extra["my_key"]["a"], static_cast<int>(i));
  }
  nlohmann::json doc = PoseTrackToJson(track);
  EXPECT_EQ(doc["units"], "mm");
  EXPECT_EQ(doc["convention"], "OpenCV camera; X_cam = R * X_model + t");
  EXPECT_EQ(doc["frames"][0]["R"].size(), 9u);
  std::filesystem::remove(path);
}

// WritePoseTrack writes frame by frame (no second copy of a 300,000-frame document): the bytes must be exactly
// those of the whole document's dump, for no frame, one frame and frames with nested, empty and escaped extras.
TEST(PoseTrack, WrittenFileIsTheDocumentDumpByteForByte) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("twinlabel_pose_track_bytes_" + std::to_string(::getpid()) + ".json")).string();
  PoseTrack track;
  track.camera = *CameraModel::FromK((Eigen::Matrix3d() << 800, 0, 319.5, 0, 790, 239.5, 0, 0, 1).finished(), 640,
                                     480, {-0.2, 0.05, 0.001, -0.002, 0.01});
  track.fps = 50;
  auto read_bytes = [&] {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  for (int frames : {0, 1, 4}) {
    SCOPED_TRACE(frames);
    track.frames.clear();
    for (int i = 0; i < frames; ++i) {
      PoseTrackFrame f;
      f.index = 7 * i;
      f.cam_from_twin = Rigid3::Exp((Vector6d() << i, -i, 100 + i, 0.1 * i, 0.2, -0.3).finished());
      if (i % 2 == 1) f.extra = {{"source", "fused"}, {"quality", {{"inliers", 40 + i}, {"confidence", 0.5}}}};
      if (i == 2) f.extra = {{"note", "line one\nline \"two\"\n frames: []"}, {"quality", nlohmann::json::object()},
                             {"list", nlohmann::json::array()}};
      track.frames.push_back(f);
    }
    ASSERT_TRUE(WritePoseTrack(path, track).ok());
    EXPECT_EQ(read_bytes(), PoseTrackToJson(track).dump(1) + "\n");
  }
  track.camera = *CameraModel::FromK(track.camera.K(), 640, 480);  // no "dist" key
  ASSERT_TRUE(WritePoseTrack(path, track).ok());
  EXPECT_EQ(read_bytes(), PoseTrackToJson(track).dump(1) + "\n");
  std::filesystem::remove(path);
}

TEST(PoseTrack, RejectsNonFiniteWithFrameIndex) {
  nlohmann::json doc = MinimalDoc();
  doc["frames"][1]["t"][2] = std::numeric_limits<double>::quiet_NaN();
  StatusOr<PoseTrack> track = ParsePoseTrack(doc);
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.status().message().find("frame index 5"), std::string::npos) << track.status().message();
  EXPECT_NE(track.status().message().find("NaN"), std::string::npos);

  doc = MinimalDoc();
  doc["frames"][0]["R"][4] = std::numeric_limits<double>::infinity();
  track = ParsePoseTrack(doc);
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.status().message().find("frame index 0"), std::string::npos) << track.status().message();
}

TEST(PoseTrack, RejectsNonRotation) {
  nlohmann::json doc = MinimalDoc();
  doc["frames"][1]["R"] = {2, 0, 0, 0, 1, 0, 0, 0, 1};
  StatusOr<PoseTrack> track = ParsePoseTrack(doc);
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.status().message().find("frame index 5"), std::string::npos);
  EXPECT_NE(track.status().message().find("not a rotation"), std::string::npos) << track.status().message();

  doc["frames"][1]["R"] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};  // a reflection
  track = ParsePoseTrack(doc);
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.status().message().find("reflection"), std::string::npos) << track.status().message();
}

TEST(PoseTrack, RejectsStructuralProblems) {
  nlohmann::json doc = MinimalDoc();
  doc.erase("K");
  EXPECT_FALSE(ParsePoseTrack(doc).ok());
  doc = MinimalDoc();
  doc["units"] = "m";
  EXPECT_FALSE(ParsePoseTrack(doc).ok());
  doc = MinimalDoc();
  doc["frames"][1]["index"] = 0;
  StatusOr<PoseTrack> dup = ParsePoseTrack(doc);
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.status().message().find("twice"), std::string::npos);
  doc = MinimalDoc();
  doc["frames"][0]["t"] = {1, 2};
  EXPECT_FALSE(ParsePoseTrack(doc).ok());
  const std::string path = (std::filesystem::temp_directory_path() / ("twinlabel_pose_track_bad_" + std::to_string(::getpid()) + ".json")).string();
  std::ofstream(path) << "{ not json";
  StatusOr<PoseTrack> bad = ReadPoseTrack(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("not valid JSON"), std::string::npos);
  // Found by fuzzing: a number too large for a double made the JSON parser throw out_of_range, which escaped.
  std::ofstream(path) << "{\"K\": [[1e999, 0, 1], [0, 1, 1], [0, 0, 1]], \"frames\": []}";
  StatusOr<PoseTrack> huge = ReadPoseTrack(path);
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.status().message().find("not valid JSON"), std::string::npos) << huge.status().message();
  std::filesystem::remove(path);
  EXPECT_FALSE(ReadPoseTrack("/nonexistent/track.json").ok());
}

TEST(PoseTrack, WriteRejectsInvalidPose) {
  PoseTrack track;
  track.camera = *CameraModel::FromK(Eigen::Vector3d(100, 100, 1).asDiagonal().toDenseMatrix(), 10, 10);
  PoseTrackFrame f;
  f.index = 3;
  f.cam_from_twin.translation.x() = std::numeric_limits<double>::quiet_NaN();
  track.frames.push_back(f);
  const std::string path = (std::filesystem::temp_directory_path() / ("twinlabel_pose_track_nan_" + std::to_string(::getpid()) + ".json")).string();
  Status s = WritePoseTrack(path, track);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame 3"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace twinlabel
