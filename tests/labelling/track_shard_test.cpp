// Shard files (labelling/track_shard.h): what is written is read back bit for bit (poses as stored quaternions,
// every quality figure, unknown figures as NaN, gaps and arrivals per task), and damaged files are refused by name.
#include "labelling/track_shard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

TrackShard MakeShard() {
  TrackShard s;
  s.identity = {"2025-01-01T00:00:00.000Z", 1, "seq", "2025-01-01T00:00:00.001Z"};
  s.project_path = "p.twinlabel";
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 500, 256, 0, 0, 1;
  s.camera = CameraModel::FromK(K, 640, 512, {}).value();
  s.fps = 60;
  s.frame_count = 100;
  s.settings_digest = "track-settings-v2;a=1;";
  // A quaternion whose norm is 1 only to rounding: the file must keep its bits, not re-normalise them.
  Rigid3 key0;
  key0.rotation = Eigen::Quaterniond(0.7071067811865476, 0.7071067811865475, 1e-17, 0.0);
  key0.translation = Eigen::Vector3d(1.0 / 3.0, -2.5, 250.0);
  Rigid3 key1 = key0;
  key1.translation.x() += 0.1;
  s.keyframes = {{10, key0}, {50, key1}};
  s.shard_index = 1;
  s.shard_count = 3;
  s.tasks_in_plan = 3;
  TrackTaskOutput o;
  o.task = {TrackTaskKind::kInterval, 10, 50, 11, 49};
  o.clear_first = 11;
  o.clear_last = 49;
  o.signature = "v1|sig";
  for (int64_t f = 11; f <= 30; ++f) {
    FramePose p;
    p.frame = f;
    p.cam_from_twin = key0;
    p.cam_from_twin.translation.z() += 0.001 * static_cast<double>(f);
    p.source = f % 2 ? PoseSource::kFused : PoseSource::kInterpolated;
    p.quality.confidence = 0.1 * static_cast<double>(f % 10);
    if (f % 2) {
      p.quality.inliers = f;
      p.quality.disagreement_mm = 0.25 + 1e-13 * static_cast<double>(f);
      p.quality.reacquired = f == 13;
    }
    o.poses.push_back(p);
  }
  o.gaps = {{31, 49, "not_found"}};
  TrackArrival a;
  a.keyframe = 50;
  a.from_keyframe = 10;
  a.cam_from_twin = key1;
  a.residual_mm = 0.123456789012345;
  o.arrivals = {a};
  s.tasks = {o};
  return s;
}

TEST(TrackShardFile, RoundTripKeepsEveryBit) {
  testing_util::TempDir dir;
  const TrackShard written = MakeShard();
  ASSERT_TRUE(WriteTrackShard(dir.File("s.json"), written).ok());
  StatusOr<TrackShard> read = ReadTrackShard(dir.File("s.json"));
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_TRUE(read->identity == written.identity);
  EXPECT_EQ(read->settings_digest, written.settings_digest);
  EXPECT_EQ(read->shard_index, 1);
  EXPECT_EQ(read->shard_count, 3);
  ASSERT_EQ(read->keyframes.size(), 2u);
  EXPECT_TRUE(read->keyframes[0].cam_from_twin.rotation.coeffs() == written.keyframes[0].cam_from_twin.rotation.coeffs());
  ASSERT_EQ(read->tasks.size(), 1u);
  const TrackTaskOutput &a = written.tasks[0], &b = read->tasks[0];
  EXPECT_EQ(b.signature, a.signature);
  EXPECT_EQ(b.task.key0, 10);
  EXPECT_EQ(b.task.kind, TrackTaskKind::kInterval);
  ASSERT_EQ(b.poses.size(), a.poses.size());
  for (size_t i = 0; i < a.poses.size(); ++i) {
    const FramePose &x = a.poses[i], &y = b.poses[i];
    EXPECT_EQ(x.frame, y.frame);
    EXPECT_TRUE(x.cam_from_twin.rotation.coeffs() == y.cam_from_twin.rotation.coeffs());
    EXPECT_TRUE(x.cam_from_twin.translation == y.cam_from_twin.translation);
    EXPECT_EQ(x.source, y.source);
    EXPECT_EQ(x.quality.inliers, y.quality.inliers);
    EXPECT_EQ(x.quality.confidence, y.quality.confidence);
    EXPECT_EQ(x.quality.reacquired, y.quality.reacquired);
    if (std::isnan(x.quality.disagreement_mm)) EXPECT_TRUE(std::isnan(y.quality.disagreement_mm));
    else EXPECT_EQ(x.quality.disagreement_mm, y.quality.disagreement_mm);
    EXPECT_TRUE(std::isnan(y.quality.reprojection_px));
  }
  ASSERT_EQ(b.gaps.size(), 1u);
  EXPECT_EQ(b.gaps[0].reason, "not_found");
  ASSERT_EQ(b.arrivals.size(), 1u);
  EXPECT_EQ(b.arrivals[0].residual_mm, a.arrivals[0].residual_mm);
}

TEST(TrackShardFile, DamagedFilesAreRefusedByName) {
  testing_util::TempDir dir;
  const std::string path = dir.File("s.json");
  ASSERT_TRUE(WriteTrackShard(path, MakeShard()).ok());
  const nlohmann::json good = nlohmann::json::parse(std::ifstream(path));
  auto refused = [&](const nlohmann::json& doc, const std::string& why) {
    const std::string bad = dir.File("bad.json");
    std::ofstream(bad) << doc.dump();
    StatusOr<TrackShard> r = ReadTrackShard(bad);
    ASSERT_FALSE(r.ok()) << why;
    EXPECT_NE(r.status().message().find(bad), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(why), std::string::npos) << r.status().message();
  };
  nlohmann::json doc = good;
  doc["track_shard"]["format"] = "twinlabel-track-shard-v9";
  refused(doc, "this build reads");
  doc = good;
  doc["frames"][3]["index"] = 70;  // outside its task
  refused(doc, "lies in no task");
  doc = good;
  doc["track_shard"]["tasks"][0]["gaps"] = 2;
  refused(doc, "lists 20 frames and 2 gaps");
  doc = good;
  doc["frames"][0].erase("q");
  refused(doc, "damaged or incomplete");
  doc = good;
  doc["frames"][0]["q"] = {1.0, 1.0, 0.0, 0.0};  // not a unit quaternion
  refused(doc, "damaged or incomplete");
  StatusOr<TrackShard> missing = ReadTrackShard(dir.File("none.json"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("none.json"), std::string::npos);
}

}  // namespace
}  // namespace twinlabel
