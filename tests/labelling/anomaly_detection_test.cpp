#include "labelling/anomaly_detection.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace twinlabel {
namespace {

CameraModel TestCamera() {
  CameraModel cam;
  cam.width = 640;
  cam.height = 512;
  cam.fx = cam.fy = 600;
  cam.cx = 319.5;
  cam.cy = 255.5;
  return cam;
}

// A smooth camera orbit around a twin 200 mm away, with tracking noise of 0.05 mm / 0.02 degrees.
std::vector<PoseSample> SmoothTrack(int n, double speed = 1.0) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<PoseSample> out;
  for (int f = 0; f < n; ++f) {
    const double a = speed * 0.004 * f;
    PoseSample s;
    s.frame = f;
    s.R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix() *
          Eigen::AngleAxisd(0.3 * std::sin(a), Eigen::Vector3d::UnitX()).toRotationMatrix() *
          Eigen::AngleAxisd(noise(rng) * 0.02 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    s.t = Eigen::Vector3d(10 * std::sin(2 * a), 5 * std::cos(a), 200 + 30 * std::sin(a)) +
          0.05 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    s.is_keyframe = (f % 100 == 0);
    s.is_tracked = !s.is_keyframe;
    s.inliers = 120;
    s.reprojection_px = 0.6;
    s.visible_fraction = 0.9;
    out.push_back(s);
  }
  return out;
}

std::vector<AnomalyFlag> OfType(const std::vector<AnomalyFlag>& flags, AnomalyType type) {
  std::vector<AnomalyFlag> out;
  for (const auto& f : flags)
    if (f.type == type) out.push_back(f);
  return out;
}

TEST(AnomalyDetection, CleanTracksRaiseNoFlag) {
  for (double speed : {1.0, 4.0}) {
    const auto flags = DetectAnomalies(SmoothTrack(600, speed), Eigen::Vector3d::Zero(), TestCamera());
    EXPECT_TRUE(flags.empty()) << "speed " << speed << ": first flag " << AnomalyTypeName(flags.front().type)
                               << " at " << flags.front().first;
  }
}

TEST(AnomalyDetection, TeleportIsAbrupt) {
  auto track = SmoothTrack(300);
  track[150].t += Eigen::Vector3d(40, 0, 0);
  const auto flags = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                            AnomalyType::kAbruptTranslation);
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags[0].first, 150);
  EXPECT_EQ(flags[0].last, 151);
  EXPECT_NEAR(flags[0].value, 40.0, 1.0);
}

TEST(AnomalyDetection, RotationJumpIsAbrupt) {
  auto track = SmoothTrack(300);
  for (size_t i = 200; i < track.size(); ++i)
    track[i].R = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() * track[i].R;
  const auto flags = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                            AnomalyType::kAbruptRotation);
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags[0].first, 200);
  EXPECT_NEAR(flags[0].value, 0.2 * 180 / M_PI, 0.5);
}

TEST(AnomalyDetection, NaNAndNonOrthonormalAreDegenerate) {
  auto track = SmoothTrack(100);
  track[40].t.x() = std::numeric_limits<double>::quiet_NaN();
  track[60].R(0, 0) *= 1.1;
  const auto flags = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()), AnomalyType::kDegenerate);
  ASSERT_EQ(flags.size(), 2u);
  EXPECT_EQ(flags[0].first, 40);
  EXPECT_EQ(flags[1].first, 60);
}

TEST(AnomalyDetection, BehindCameraAndOutsideImage) {
  auto track = SmoothTrack(100);
  track[30].t.z() = -50;
  track[70].t.x() = 400;  // centroid at x/z = 2, far outside the 640 px image
  const auto all = DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera());
  const auto behind = OfType(all, AnomalyType::kBehindCamera);
  ASSERT_EQ(behind.size(), 1u);
  EXPECT_EQ(behind[0].first, 30);
  const auto outside = OfType(all, AnomalyType::kOutsideImage);
  ASSERT_EQ(outside.size(), 1u);
  EXPECT_EQ(outside[0].first, 70);
}

TEST(AnomalyDetection, DropoutIsAGapAndWeakTrackingIsFlagged) {
  auto track = SmoothTrack(200);
  track.erase(track.begin() + 120, track.begin() + 125);  // frames 120..124 missing
  track[50].inliers = 4;
  const auto all = DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera());
  const auto gaps = OfType(all, AnomalyType::kGap);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].first, 120);
  EXPECT_EQ(gaps[0].last, 124);
  EXPECT_EQ(gaps[0].value, 5);
  const auto weak = OfType(all, AnomalyType::kWeakTracking);
  ASSERT_EQ(weak.size(), 1u);
  EXPECT_EQ(weak[0].first, 50);
}

TEST(AnomalyDetection, KeyframeOffBy15mmDisagreesWithBothArrivals) {
  auto track = SmoothTrack(300);
  for (auto& s : track) {
    if (!s.is_keyframe || s.frame == 0) continue;
    // Arriving tracks agree with the true pose within tracking noise.
    s.forward_R = s.backward_R = s.R;
    s.forward_t = s.t + Eigen::Vector3d(0.3, 0, 0);
    s.backward_t = s.t - Eigen::Vector3d(0.2, 0, 0);
  }
  track[200].t += Eigen::Vector3d(0, 15, 0);  // the expert misplaced keyframe 200 by 15 mm
  const auto all = DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera());
  const auto mismatch = OfType(all, AnomalyType::kKeyframeMismatch);
  ASSERT_EQ(mismatch.size(), 1u);
  EXPECT_EQ(mismatch[0].first, 200);
  EXPECT_NEAR(mismatch[0].value, 15.0, 0.5);
}

// Arrivals as the tracker stores them: a track starting at a misplaced keyframe carries the error to the keyframe
// it reaches. Keyframes 0, 100, 200, 300 (300 frames + 1); keyframe 100 is off by 12 mm.
TEST(AnomalyDetection, AMisplacedKeyframeIsFlaggedAloneNotTheEndsItsTracksReach) {
  auto track = SmoothTrack(301);
  const Eigen::Vector3d error(12, 0, 0);
  auto arrive = [&](int at, int from) {
    PoseSample& s = track[static_cast<size_t>(at)];
    const Eigen::Vector3d carried = from == 100 ? error : Eigen::Vector3d::Zero();
    if (from < at) {
      s.forward_R = s.R;
      s.forward_t = s.t + carried + Eigen::Vector3d(0.2, 0, 0);
    } else {
      s.backward_R = s.R;
      s.backward_t = s.t + carried - Eigen::Vector3d(0.2, 0, 0);
    }
  };
  arrive(0, 100);
  arrive(100, 0);
  arrive(100, 200);
  arrive(200, 100);
  arrive(200, 300);
  arrive(300, 200);
  track[100].t += error;  // the expert's misplaced keyframe (the true pose is what the tracks see)
  const auto mismatch = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                               AnomalyType::kKeyframeMismatch);
  ASSERT_EQ(mismatch.size(), 1u);
  EXPECT_EQ(mismatch[0].first, 100);
  EXPECT_NEAR(mismatch[0].value, 12.0, 0.5);

  // Without the arrival from 200, keyframe 100 has one (disagreeing) arrival and so does keyframe 0: nothing
  // tells which end is wrong, so both are flagged.
  track[100].backward_R.reset();
  track[100].backward_t.reset();
  const auto both = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                           AnomalyType::kKeyframeMismatch);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].first, 0);
  EXPECT_EQ(both[1].first, 100);
}

TEST(AnomalyDetection, StoredDisagreementFlagsFusedFrames) {
  auto track = SmoothTrack(100);
  for (int f = 20; f < 60; ++f) track[f].disagreement_mm = f >= 40 && f < 45 ? 8.0 : 0.5;
  const auto flags = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                            AnomalyType::kTrackDisagreement);
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags[0].first, 40);
  EXPECT_EQ(flags[0].last, 44);
  EXPECT_NEAR(flags[0].value, 8.0, 1e-9);
}

TEST(AnomalyDetection, ForwardBackwardDisagreement) {
  auto track = SmoothTrack(100);
  for (int f = 30; f < 40; ++f) {
    track[f].forward_R = track[f].backward_R = track[f].R;
    track[f].forward_t = track[f].t;
    track[f].backward_t = track[f].t + Eigen::Vector3d(0, 0, f < 35 ? 1.0 : 9.0);
  }
  const auto flags = OfType(DetectAnomalies(track, Eigen::Vector3d::Zero(), TestCamera()),
                            AnomalyType::kTrackDisagreement);
  ASSERT_EQ(flags.size(), 1u);
  EXPECT_EQ(flags[0].first, 35);
  EXPECT_EQ(flags[0].last, 39);
}

TEST(AnomalyDetection, TypeNamesRoundTrip) {
  for (int i = 0; i <= static_cast<int>(AnomalyType::kGap); ++i) {
    const auto type = static_cast<AnomalyType>(i);
    ASSERT_EQ(AnomalyTypeFromName(AnomalyTypeName(type)), type);
  }
  EXPECT_FALSE(AnomalyTypeFromName("nonsense").has_value());
}

}  // namespace
}  // namespace twinlabel
