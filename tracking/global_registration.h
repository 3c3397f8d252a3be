#pragma once
// Global rigid registration of two point sets (mm) without an initial pose: voxel downsampling, removal of
// isolated points, FPFH features, RANSAC over feature correspondences with edge-length pruning, verification of
// the best distinct hypotheses by ICP on the downsampled clouds, then point-to-plane ICP (RegisterIcp) of the
// finalists on the full clouds. Deterministic for a seed.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct GlobalRegistrationOptions {
  // Voxel edge for downsampling (mm); 0 = 2.5 % of the larger bounding-box diagonal of the two clouds.
  double voxel_mm = 0;
  // After downsampling, points with fewer than outlier_min_neighbours others within outlier_radius_voxels are
  // dropped (clutter); 0 keeps all. A surface sampled at the voxel size has about 12 within 2 voxels.
  double outlier_radius_voxels = 2.0;
  int outlier_min_neighbours = 6;
  // Neighbours for the normals of the downsampled clouds (EstimateNormals).
  int normal_neighbours = 16;
  // FPFH neighbourhood radius, in voxels.
  double feature_radius_voxels = 5.0;
  // RANSAC: samples drawn at most, and the confidence at which it stops early (0 = never stop early).
  int ransac_max_iterations = 200000;
  int ransac_min_iterations = 2000;
  double ransac_confidence = 0.99999;
  // Edge-length pruning: in a sample of three correspondences, each pair's shorter edge is at least this
  // fraction of the longer one (source vs target).
  double edge_length_ratio = 0.9;
  // A correspondence agrees with a hypothesis when mapped within this many voxels.
  double inlier_voxels = 1.5;
  // Distinct best hypotheses verified by ICP on the downsampled clouds; the best-fitting one is refined.
  int candidates = 8;
  // Of the verified hypotheses, up to `finalists` distinct ones scoring at least finalist_score_ratio of the best
  // are each refined on the full clouds; the one that lies best on the target's tangent planes wins (this
  // separates the near-symmetric poses of an organ).
  int finalists = 3;
  double finalist_score_ratio = 0.8;
  // Also verify the best pose turned by 180 degrees about each principal axis of the target (near-symmetric shapes).
  bool try_symmetric_turns = true;
  // When the source covers clearly more surface than the target (a model onto a partial view), solve target onto
  // source and invert: the scores are measured on the smaller cloud.
  bool register_smaller_onto_larger = true;
  // Final point-to-plane ICP on the full clouds: correspondence distance (voxels) and iteration cap.
  double refine_voxels = 1.5;
  int refine_iterations = 60;
  uint32_t seed = 1;
  bool Check() const;
};

struct GlobalRegistrationResult {
  Rigid3 target_from_source;
  // Final ICP figures: RMS distance of the inlier pairs (mm) and the fraction of source points with a target
  // point within the refine distance (measured source to target also when swapped).
  double rmse = 0;
  double fitness = 0;
  int icp_iterations = 0;
  Rigid3 coarse_target_from_source;  // the verified RANSAC hypothesis, before the final ICP
  double voxel_mm = 0;
  // After downsampling, points with fewer than outlier_min_neighbours others within outlier_radius_voxels are
  // dropped (clutter); 0 keeps all. A surface sampled at the voxel size has about 12 within 2 voxels.
  double outlier_radius_voxels = 2.0;
  int outlier_min_neighbours = 6;
  size_t source_samples = 0, target_samples = 0;  // points after downsampling
  size_t correspondences = 0;                     // feature matches RANSAC drew from
  size_t ransac_inliers = 0;                      // of those, how many agree with the coarse pose
  int ransac_iterations = 0;
  size_t finalists = 0;                           // hypotheses refined on the full clouds
  bool swapped = false;                           // solved as target onto source, then inverted
  // The distinct verified hypotheses (target_from_source, after the ICP on the downsampled clouds), best agreement
  // first, for callers that judge them with knowledge the search lacks (what a camera can see of the source).
  std::vector<Rigid3> hypotheses;
  struct Timing {
    double downsample_ms = 0, features_ms = 0, matching_ms = 0, ransac_ms = 0, verify_ms = 0, refine_ms = 0,
           total_ms = 0;
  } timing;
};

// Registers source onto target. target_normals (one per target point, optional) are used by the final ICP and
// otherwise estimated. Fails with a message when the clouds are too small for the voxel size or no hypothesis
// is found.
StatusOr<GlobalRegistrationResult> RegisterGlobal(const std::vector<Eigen::Vector3d>& source,
                                                  const std::vector<Eigen::Vector3d>& target,
                                                  const GlobalRegistrationOptions& options = {},
                                                  const std::vector<Eigen::Vector3d>& target_normals = {});

}  // namespace twinlabel
