#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tracking/track_fusion.h"

namespace twinlabel {
namespace {

const Eigen::Vector3d kPivot(10.0, -5.0, 3.0);

Rigid3 GroundTruth(int64_t i) {
  const double t = static_cast<double>(i) / 100.0;
  Vector6d xi;
  xi << 5.0 * std::sin(t), -3.0 * t, 150.0 + 10.0 * t, 0.3 * t, -0.2 * std::sin(2 * t), 0.1 + 0.4 * t;
  return Rigid3::Exp(xi);
}

// A track that drifts away from the ground truth, the drift growing with the distance from `from`.
std::vector<TrackedPose> DriftingTrack(int64_t from, int64_t to, const Vector6d& drift_at_far, double confidence,
                                       uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1e-4);
  std::vector<TrackedPose> out;
  const int64_t step = to > from ? 1 : -1;
  const double span = static_cast<double>(std::abs(to - from));
  for (int64_t i = from + step;; i += step) {
    const double s = static_cast<double>(std::abs(i - from)) / span;
    Vector6d n;
    for (int k = 0; k < 6; ++k) n[k] = noise(rng);
    TrackedPose p;
    p.index = i;
    const Rigid3 pivot(Eigen::Quaterniond::Identity(), kPivot);
    p.cam_from_twin = GroundTruth(i) * pivot * Rigid3::Exp(s * drift_at_far + n) * pivot.Inverse();
    p.quality.confidence = confidence;
    out.push_back(p);
    if (i == to) break;
  }
  return out;
}

double ErrorMm(const Rigid3& a, const Rigid3& b) { return PoseDifferenceMm(a, b, kPivot, 50.0); }

FusionOptions Options() {
  FusionOptions options;
  options.pivot_in_twin = kPivot;
  options.twin_radius_mm = 50.0;
  return options;
}

TEST(FusionTracking, InterpolateAboutPivotMovesThePivotLinearly) {
  const Rigid3 a = GroundTruth(0), b = GroundTruth(100);
  EXPECT_TRUE(InterpolateAboutPivot(a, b, 0.0, kPivot).IsApprox(a, 1e-9, 1e-9));
  EXPECT_TRUE(InterpolateAboutPivot(a, b, 1.0, kPivot).IsApprox(b, 1e-9, 1e-9));
  const Rigid3 mid = InterpolateAboutPivot(a, b, 0.5, kPivot);
  EXPECT_LT(((mid * kPivot) - 0.5 * ((a * kPivot) + (b * kPivot))).norm(), 1e-9);
  EXPECT_NEAR(RotationDistance(a, mid), 0.5 * RotationDistance(a, b), 1e-9);
}

TEST(FusionTracking, DriftCorrectionAndBlendingRemoveMostDrift) {
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = GroundTruth(0);
  tracks.pose1 = GroundTruth(100);
  Vector6d drift_f, drift_b;
  drift_f << 2.0, -1.0, 1.5, 0.02, 0.01, -0.015;
  drift_b << -1.5, 1.0, -2.0, -0.01, 0.02, 0.01;
  tracks.forward = DriftingTrack(0, 100, drift_f, 0.9, 1);
  tracks.backward = DriftingTrack(100, 0, drift_b, 0.9, 2);
  double raw_max = 0.0;
  for (const TrackedPose& p : tracks.forward) raw_max = std::max(raw_max, ErrorMm(p.cam_from_twin, GroundTruth(p.index)));
  ASSERT_GT(raw_max, 2.0);

  const IntervalFusionResult fused = FuseInterval(tracks, Options());
  EXPECT_TRUE(fused.forward_reached);
  EXPECT_TRUE(fused.backward_reached);
  EXPECT_GT(fused.forward_residual_mm, 2.0);
  ASSERT_EQ(fused.poses.size(), 99u);
  EXPECT_EQ(fused.num_fused, 99);
  double fused_max = 0.0;
  for (const PropagatedPose& p : fused.poses) {
    EXPECT_EQ(p.provenance, PoseProvenance::kFused);
    fused_max = std::max(fused_max, ErrorMm(p.cam_from_twin, GroundTruth(p.index)));
    EXPECT_GE(p.quality.disagreement_mm, 0.0);
    EXPECT_LE(p.quality.confidence, 0.9 + 1e-9);
  }
  // The synthetic drift is a pure ramp, so drift correction removes it up to the noise.
  EXPECT_LT(fused_max, 0.03);
  EXPECT_EQ(fused.poses.front().index, 1);
  EXPECT_EQ(fused.poses.back().index, 99);
}

TEST(FusionTracking, WithoutDriftCorrectionBlendingStillFavoursTheNearKeyframe) {
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = GroundTruth(0);
  tracks.pose1 = GroundTruth(100);
  Vector6d drift;
  drift << 3.0, 0.0, 0.0, 0.0, 0.03, 0.0;
  tracks.forward = DriftingTrack(0, 100, drift, 0.9, 3);
  tracks.backward = DriftingTrack(100, 0, drift, 0.9, 4);
  FusionOptions options = Options();
  options.drift_correction = false;
  const IntervalFusionResult fused = FuseInterval(tracks, options);
  ASSERT_EQ(fused.poses.size(), 99u);
  double raw_max = 0.0, fused_max = 0.0;
  for (size_t k = 0; k < fused.poses.size(); ++k) {
    raw_max = std::max(raw_max, ErrorMm(tracks.forward[k].cam_from_twin, GroundTruth(tracks.forward[k].index)));
    fused_max = std::max(fused_max, ErrorMm(fused.poses[k].cam_from_twin, GroundTruth(fused.poses[k].index)));
  }
  // Equal drift rates from both ends: the blend halves the worst error (at mid-interval).
  EXPECT_LT(fused_max, 0.55 * raw_max);
  EXPECT_GT(fused_max, 0.4 * raw_max);
}

TEST(FusionTracking, GapsAreInterpolatedAndProvenanceIsKept) {
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = GroundTruth(0);
  tracks.pose1 = GroundTruth(100);
  const Vector6d zero = Vector6d::Zero();
  tracks.forward = DriftingTrack(0, 100, zero, 0.8, 5);
  tracks.forward.resize(50);  // frames 1..50
  tracks.backward = DriftingTrack(100, 0, zero, 0.7, 6);
  tracks.backward.resize(30);  // frames 99..70
  // 19 frames, longer than the default limit (15: 0.25 s at 60 fps): a gap of frames the twin was not found in.
  const IntervalFusionResult limited = FuseInterval(tracks, Options());
  EXPECT_EQ(limited.num_interpolated, 0);
  EXPECT_EQ(limited.num_lost, 19);
  ASSERT_EQ(limited.gaps.size(), 1u);
  EXPECT_EQ(limited.gaps[0].first, 51);
  EXPECT_EQ(limited.gaps[0].last, 69);
  EXPECT_EQ(limited.gaps[0].reason, GapReason::kNotFound);
  FusionOptions longer = Options();
  longer.max_interpolated_frames = 20;
  const IntervalFusionResult fused = FuseInterval(tracks, longer);
  EXPECT_FALSE(fused.forward_reached);
  EXPECT_FALSE(fused.backward_reached);
  EXPECT_EQ(fused.num_forward_only, 50);
  EXPECT_EQ(fused.num_backward_only, 30);
  EXPECT_EQ(fused.num_interpolated, 19);
  EXPECT_EQ(fused.num_fused, 0);
  ASSERT_EQ(fused.poses.size(), 99u);
  for (const PropagatedPose& p : fused.poses) {
    if (p.index <= 50) {
      EXPECT_EQ(p.provenance, PoseProvenance::kTrackedForward) << p.index;
    } else if (p.index < 70) {
      EXPECT_EQ(p.provenance, PoseProvenance::kInterpolated) << p.index;
      EXPECT_NEAR(p.quality.confidence, 0.1, 1e-12);
      // The ground truth is smooth, so interpolation across 20 frames stays within a fraction of a millimetre.
      EXPECT_LT(ErrorMm(p.cam_from_twin, GroundTruth(p.index)), 0.5) << p.index;
    } else {
      EXPECT_EQ(p.provenance, PoseProvenance::kTrackedBackward) << p.index;
    }
  }

  FusionOptions no_gaps = Options();
  no_gaps.interpolate_gaps = false;
  const IntervalFusionResult sparse = FuseInterval(tracks, no_gaps);
  EXPECT_EQ(sparse.poses.size(), 80u);
  EXPECT_EQ(sparse.num_interpolated, 0);
}

TEST(FusionTracking, LargeResidualIsNotSpreadAndLowersConfidence) {
  IntervalTracks tracks;
  tracks.k0 = 0;
  tracks.k1 = 100;
  tracks.pose0 = GroundTruth(0);
  tracks.pose1 = GroundTruth(100);
  Vector6d drift;
  drift << 60.0, 0.0, 0.0, 0.0, 0.0, 0.0;  // beyond max_correction_mm
  tracks.forward = DriftingTrack(0, 100, drift, 0.9, 7);
  const IntervalFusionResult fused = FuseInterval(tracks, Options());
  EXPECT_TRUE(fused.forward_reached);
  EXPECT_GT(fused.forward_residual_mm, 50.0);
  ASSERT_EQ(fused.poses.size(), 99u);
  EXPECT_NEAR(fused.poses[49].quality.confidence, 0.45, 1e-12);
  // Not corrected: frame 50 still carries half the drift.
  EXPECT_NEAR(ErrorMm(fused.poses[49].cam_from_twin, GroundTruth(50)), 30.0, 0.1);
}

TEST(FusionTracking, OpenEndsKeepTheirDirection) {
  std::vector<TrackedPose> backward = DriftingTrack(50, 40, Vector6d::Zero(), 0.6, 8);
  const std::vector<PropagatedPose> poses = OpenEndPoses(backward, false);
  ASSERT_EQ(poses.size(), 10u);
  EXPECT_EQ(poses.front().index, 40);
  EXPECT_EQ(poses.back().index, 49);
  for (const PropagatedPose& p : poses) EXPECT_EQ(p.provenance, PoseProvenance::kTrackedBackward);
  EXPECT_EQ(OpenEndPoses(backward, true).front().provenance, PoseProvenance::kTrackedForward);
}

TEST(FusionTracking, ProvenanceNamesRoundTrip) {
  for (PoseProvenance p : {PoseProvenance::kKeyframe, PoseProvenance::kTrackedForward,
                           PoseProvenance::kTrackedBackward, PoseProvenance::kFused, PoseProvenance::kInterpolated}) {
    EXPECT_EQ(ProvenanceFromName(ProvenanceName(p)), p);
  }
  EXPECT_FALSE(ProvenanceFromName("guessed").has_value());
  EXPECT_STREQ(ProvenanceName(PoseProvenance::kTrackedBackward), "tracked_backward");
}

}  // namespace
}  // namespace twinlabel
