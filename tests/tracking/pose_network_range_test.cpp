// The out-of-range warning of a pose network (tracking/pose_network_range.h): quiet for predictions like the
// training data, fires for a pose outside it (translation, rotation), an image unlike the training images, or a
// rotation output far from orthonormal; the card's training_distribution is read back from JSON.
#include "tracking/pose_network_range.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

namespace twinlabel {
namespace {

// Training labels: a kidney 120-180 mm in front of the camera, turned up to ~20 degrees about a mean rotation.
struct TrainingSet {
  std::vector<Rigid3> poses;
  Eigen::Matrix3d mean_R;
};

TrainingSet MakeTrainingSet() {
  TrainingSet set;
  set.mean_R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.35 * std::abs(u(rng)), axis).toRotationMatrix() * set.mean_R;
    set.poses.emplace_back(R, Eigen::Vector3d(15 * u(rng), 10 * u(rng), 150 + 30 * u(rng)));
  }
  return set;
}

// The card JSON as train_pose_net.py writes its training_distribution.
nlohmann::json DistributionJson(const TrainingSet& set) {
  std::vector<double> lo(12, 1e9), hi(12, -1e9), sum(12, 0), sq(12, 0);
  double max_angle = 0;
  for (const Rigid3& p : set.poses) {
    const auto r = p.RotationRowMajor();
    for (size_t i = 0; i < 12; ++i) {
      const double v = i < 9 ? r[i] : p.translation[static_cast<Eigen::Index>(i - 9)];
      lo[i] = std::min(lo[i], v), hi[i] = std::max(hi[i], v), sum[i] += v, sq[i] += v * v;
    }
    max_angle = std::max(max_angle, RotationDistance(p, Rigid3(set.mean_R, Eigen::Vector3d::Zero())));
  }
  std::vector<double> mean(12), sd(12), mean_R;
  const double n = static_cast<double>(set.poses.size());
  for (size_t i = 0; i < 12; ++i) mean[i] = sum[i] / n, sd[i] = std::sqrt(sq[i] / n - mean[i] * mean[i]);
  for (int i = 0; i < 9; ++i) mean_R.push_back(set.mean_R(i / 3, i % 3));
  return {{"outputs", {{"layout", "r9t3"}, {"count", set.poses.size()}, {"min", lo}, {"max", hi}, {"mean", mean},
                       {"std", sd}}},
          {"rotation", {{"mean_R", mean_R}, {"max_angle_deg", max_angle * 180 / M_PI}}},
          {"image", {{"colour_order", "rgb"}, {"channel_mean", {120.0, 80.0, 50.0}},
                     {"channel_mean_std", {15.0, 10.0, 8.0}}}}};
}

PoseNetworkCard CardFromJson(const nlohmann::json& distribution) {
  const nlohmann::json card = {
      {"format", "twinlabel-pose-network-1"},
      {"input", {{"size", 32}, {"mean", {0.5, 0.5, 0.5}}, {"std", {0.25, 0.25, 0.25}}}},
      {"K_default", {{40.0, 0.0, 15.5}, {0.0, 40.0, 15.5}, {0.0, 0.0, 1.0}}},
      {"output", {{"layout", "r9t3"}, {"count", 12}}},
      {"pose_frame", "prototype"},
      {"training_distribution", distribution}};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("twinlabel_range_card_" + std::to_string(::getpid()) + ".card.json")).string();
  std::ofstream(path) << card.dump();
  auto read = ReadPoseNetworkCard(path);
  std::filesystem::remove(path);
  EXPECT_TRUE(read.ok()) << read.status().message();
  return read.ok() ? *read : PoseNetworkCard{};
}

PoseNetworkPrediction Prediction(const Rigid3& pose, std::array<double, 3> image = {118, 83, 49}) {
  PoseNetworkPrediction p;
  p.network_pose = pose;
  p.cam_from_twin = pose;
  p.orthonormality_error = 0.02;
  p.image_mean_rgb = image;
  return p;
}

TEST(PoseNetworkRange, QuietInsideTheTrainingDataAndFiresOutside) {
  const TrainingSet set = MakeTrainingSet();
  const PoseNetworkCard card = CardFromJson(DistributionJson(set));
  ASSERT_TRUE(card.distribution.has_value());
  ASSERT_TRUE(card.distribution->mean_rotation.has_value());
  EXPECT_EQ(card.distribution->count, 200);

  // Inside: every training pose, and new poses drawn like them.
  for (const Rigid3& p : set.poses) {
    const TrainingRangeCheck c = CheckTrainingRange(card, Prediction(p));
    ASSERT_TRUE(c.distribution_known);
    EXPECT_FALSE(c.outside) << c.reasons.front();
  }
  const Rigid3 inside(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() * set.mean_R,
                      Eigen::Vector3d(5, -4, 160));
  EXPECT_FALSE(CheckTrainingRange(card, Prediction(inside)).outside);

  // Outside: twice as far from the camera as any training pose.
  const Rigid3 far(inside.rotation, Eigen::Vector3d(5, -4, 400));
  TrainingRangeCheck c = CheckTrainingRange(card, Prediction(far));
  ASSERT_TRUE(c.outside);
  EXPECT_NE(c.reasons.front().find("t_z"), std::string::npos) << c.reasons.front();
  // A rotation 90 degrees from anything trained on (the other side's kidney, say).
  const Rigid3 turned(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * set.mean_R,
                      inside.translation);
  c = CheckTrainingRange(card, Prediction(turned));
  ASSERT_TRUE(c.outside);
  EXPECT_NE(c.reasons.front().find("rotation"), std::string::npos) << c.reasons.front();
  // Another camera or anatomy: a much darker image.
  c = CheckTrainingRange(card, Prediction(inside, {40, 20, 10}));
  ASSERT_TRUE(c.outside);
  EXPECT_NE(c.reasons.front().find("image red"), std::string::npos) << c.reasons.front();
  // A rotation output far from orthonormal, also without a training distribution.
  PoseNetworkPrediction skewed = Prediction(inside);
  skewed.orthonormality_error = 0.6;
  EXPECT_TRUE(CheckTrainingRange(card, skewed).outside);
  const TrainingRangeCheck old_card = CheckTrainingRange(PoseNetworkCard{}, skewed);
  EXPECT_FALSE(old_card.distribution_known);
  EXPECT_TRUE(old_card.outside);
  EXPECT_FALSE(CheckTrainingRange(PoseNetworkCard{}, Prediction(far)).outside);  // nothing known to compare with
}

TEST(PoseNetworkRange, MalformedDistributionIsRefusedWithTheKey) {
  nlohmann::json d = DistributionJson(MakeTrainingSet());
  d["rotation"]["mean_R"] = {1, 0, 0, 0, 1, 0, 0, 0, 2};
  const nlohmann::json card = {{"format", "twinlabel-pose-network-1"},
                               {"input", {{"size", 32}, {"mean", {0, 0, 0}}, {"std", {1, 1, 1}}}},
                               {"K_default", {40.0, 0.0, 15.5, 0.0, 40.0, 15.5, 0.0, 0.0, 1.0}},
                               {"output", {{"layout", "r9t3"}}},
                               {"pose_frame", "twin"},
                               {"training_distribution", d}};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("twinlabel_range_bad_" + std::to_string(::getpid()) + ".card.json")).string();
  std::ofstream(path) << card.dump();
  auto read = ReadPoseNetworkCard(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.status().message().find("mean_R"), std::string::npos) << read.status().message();
}

}  // namespace
}  // namespace twinlabel
