// Learned shard files (labelling/learned_shard.h): the frames of a run cut into contiguous parts that give the run
// back in order; what is written is read back bit for bit; a file whose frames do not add up is refused by name.
#include "labelling/learned_shard.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

TEST(LearnedShardFrames, ContiguousPartsGiveTheRunBackInOrder) {
  const std::vector<int64_t> run = {40, 0, 8, 16, 24, 32, 48};
  EXPECT_EQ(LearnedShardFrames(run, 0, 3), (std::vector<int64_t>{40, 0, 8}));
  EXPECT_EQ(LearnedShardFrames(run, 1, 3), (std::vector<int64_t>{16, 24}));
  EXPECT_EQ(LearnedShardFrames(run, 2, 3), (std::vector<int64_t>{32, 48}));
  EXPECT_EQ(LearnedShardFrames(run, 0, 1), run);
  // More shards than frames: the last parts are empty.
  EXPECT_EQ(LearnedShardFrames({5, 6}, 1, 4), (std::vector<int64_t>{6}));
  EXPECT_TRUE(LearnedShardFrames({5, 6}, 3, 4).empty());
}

LearnedShard MakeShard() {
  LearnedShard s;
  s.identity = {"2025-01-01T00:00:00.000Z", 2, "seq", "2025-01-01T00:00:00.001Z"};
  s.project_path = "p.twinlabel";
  Eigen::Matrix3d K;
  K << 160, 0, 96, 0, 160, 80, 0, 0, 1;
  s.camera = CameraModel::FromK(K, 192, 160, {}).value();
  s.fps = 30;
  s.frame_count = 20;
  s.model = {"m.onnx", "0.1.0", "fnv1a64:0123456789abcdef"};
  s.inputs_digest = "learned-inputs-v1;frame_count=20;";
  s.shard_index = 1;
  s.shard_count = 2;
  s.run_frames = 5;
  for (int64_t f : {7, 3}) {
    LearnedShardPose p;
    p.pose.frame = f;
    // Unit only to rounding: the file keeps the quaternion's bits.
    p.pose.cam_from_twin.rotation = Eigen::Quaterniond(0.7071067811865476, 0.7071067811865475, 1e-17, 0.0);
    p.pose.cam_from_twin.translation = Eigen::Vector3d(1.0 / 3.0, -2.5, 200.0 + static_cast<double>(f) / 7.0);
    p.pose.source = PoseSource::kRegisteredLearned;
    p.orthonormality_error = 1e-3 * static_cast<double>(f);
    if (f == 3) p.outside_training_range = {"t_z 201 mm beyond the training range"};
    s.poses.push_back(p);
  }
  return s;
}

StatusOr<LearnedShard> ReadBack(const std::string& path) {
  StatusOr<PoseTrack> track = ReadPoseTrack(path);
  if (!track.ok()) return track.status();
  return ParseLearnedShard(path, *track);
}

TEST(LearnedShardFile, RoundTripKeepsEveryBit) {
  testing_util::TempDir dir;
  const LearnedShard written = MakeShard();
  ASSERT_TRUE(WriteLearnedShard(dir.File("l.json"), written).ok());
  StatusOr<LearnedShard> read = ReadBack(dir.File("l.json"));
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_TRUE(read->identity == written.identity);
  EXPECT_EQ(read->model.digest, written.model.digest);
  EXPECT_EQ(read->model.version, "0.1.0");
  EXPECT_EQ(read->inputs_digest, written.inputs_digest);
  EXPECT_EQ(read->shard_index, 1);
  EXPECT_EQ(read->shard_count, 2);
  EXPECT_EQ(read->run_frames, 5);
  ASSERT_EQ(read->poses.size(), 2u);
  for (const LearnedShardPose& w : written.poses) {
    bool found = false;
    for (const LearnedShardPose& r : read->poses) {
      if (r.pose.frame != w.pose.frame) continue;
      found = true;
      EXPECT_TRUE(SameStoredPose(r.pose, w.pose)) << "frame " << w.pose.frame;
      EXPECT_EQ(r.orthonormality_error, w.orthonormality_error);
      EXPECT_EQ(r.outside_training_range, w.outside_training_range);
    }
    EXPECT_TRUE(found) << w.pose.frame;
  }
}

TEST(LearnedShardFile, AFileWhoseFramesDoNotAddUpIsRefusedByName) {
  testing_util::TempDir dir;
  const std::string path = dir.File("l.json");
  ASSERT_TRUE(WriteLearnedShard(path, MakeShard()).ok());
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["learned_shard"]["frames"] = {7, 4};  // a frame listed that the file does not hold
  const std::string bad = dir.File("bad.json");
  std::ofstream(bad) << doc.dump();
  StatusOr<LearnedShard> r = ReadBack(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(bad), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("damaged or incomplete"), std::string::npos) << r.status().message();
  std::ifstream again(path);
  doc = nlohmann::json::parse(again);
  doc["frames"][0]["source"] = "fused";
  std::ofstream(bad) << doc.dump();
  r = ReadBack(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not registered_learned"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace twinlabel
