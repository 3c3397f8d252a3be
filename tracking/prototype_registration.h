#pragma once
// Registration of a patient twin's parenchyma to a shape prototype (mm): coarse alignment of the canonical frames
// (the 4 axis-flip hypotheses that keep right-handedness), fine ICP forward (twin -> prototype) and backward
// (prototype -> twin) keeping the better by symmetric RMS distance, then a non-rigid fit of the prototype to the
// twin whose residual measures the shape difference. The rigid part is prototype_from_twin. Also PCA + ICP
// alignment of any two point sets (register align).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "tracking/canonical_frame.h"

namespace twinlabel {

struct NonRigidOptions {
  // Stiffness schedule: weight of the membrane term sum |d_i - d_j|^2 over mesh edges, decreasing.
  std::vector<double> stiffness = {50, 20, 8, 3, 1};
  int iterations_per_stiffness = 3;
  double max_distance_mm = 10.0;  // template vertices farther than this from the target are not pulled
  int cg_iterations = 200;        // conjugate-gradient cap per solve
  bool Check() const { return !stiffness.empty() && iterations_per_stiffness > 0 && max_distance_mm > 0 && cg_iterations > 0; }
};

struct NonRigidResult {
  std::vector<Eigen::Vector3d> deformed;  // template vertices after deformation (target frame, mm)
  double rms_before = 0;  // RMS template-vertex-to-target distance of the pulled vertices before (mm)
  double rms_after = 0;   // the same after the deformation (mm)
  double fitness = 0;     // fraction of template vertices within max_distance at the end
  int iterations = 0;
};

// Deforms template vertices (with faces, target frame) towards a target point set: per iteration each vertex is
// paired with its nearest target point and the displacements minimise sum w_i |d_i - (q_i - v_i)|^2 +
// stiffness * sum_edges |d_i - d_j|^2 (sparse, conjugate gradient). Duplicate vertices are welded for the edges.
StatusOr<NonRigidResult> RegisterNonRigid(const TriangleMesh& templ, const std::vector<Eigen::Vector3d>& target,
                                          const NonRigidOptions& options = {});

struct PrototypeRegistrationOptions {
  CanonicalFrameOptions frame;
  int samples = 4000;              // surface samples of each mesh for ICP and the distances
  double icp_max_distance_mm = 4;  // final ICP correspondence distance (multi-scale x4, x2, x1)
  int icp_iterations = 40;
  int hypothesis_icp_iterations = 15;  // short ICP of each axis-flip hypothesis before it is scored
  // Hypotheses and the forward/backward ICP are compared on this fraction of smallest distances in each direction,
  // so that a twin cropped by the CT's field of view (a pole cap missing) is judged by the part it has.
  double score_keep_fraction = 0.85;
  // Hypotheses whose short-ICP score is within this ratio of the best one are all refined in full; the best final
  // fit wins.
  double close_hypothesis_ratio = 1.25;
  // The twin is the other side's kidney: reflect it across its canonical X-Z plane before registering.
  bool mirror_twin = false;
  // Estimate a uniform scale (twin -> prototype) and take it out of the rigid part about the prototype's centre.
  bool estimate_scale = true;
  bool non_rigid = true;
  NonRigidOptions nonrigid;
  uint32_t seed = 1;
  bool Check() const;
};

struct PrototypeRegistrationResult {
  Rigid3 prototype_from_twin;         // rigid part (of the mirrored twin when mirrored)
  Rigid3 coarse_prototype_from_twin;  // from the canonical frames alone
  int hypothesis = 0;                 // index into AxisFlipRotations() of the chosen coarse hypothesis
  bool backward = false;              // the prototype -> twin ICP won
  double coarse_rms = 0, forward_rms = 0, backward_rms = 0, rigid_rms = 0;  // symmetric RMS distances (mm)
  int icp_iterations = 0;
  double scale = 1;  // prototype size / twin size (1 when not estimated)
  bool mirrored = false;
  Eigen::Matrix3d mirror_linear = Eigen::Matrix3d::Identity();  // p_mirrored = linear * p + offset (twin frame)
  Eigen::Vector3d mirror_offset = Eigen::Vector3d::Zero();
  CanonicalFrame twin_frame, prototype_frame;
  bool has_nonrigid = false;
  NonRigidResult nonrigid;
  // Per twin vertex: distance to the prototype surface after the rigid + scale registration (mm): the shape
  // difference.
  std::vector<double> twin_vertex_distance_mm;
  double time_ms = 0;
};

// Registers a twin's parenchyma mesh (twin frame) to a prototype mesh (prototype frame).
StatusOr<PrototypeRegistrationResult> RegisterToPrototype(const TriangleMesh& twin, const TriangleMesh& prototype,
                                                          const PrototypeRegistrationOptions& options = {});

// Symmetric RMS distance (mm) between two point sets after target_from_source: the root of the mean of squared
// nearest-neighbour distances over both directions, each direction over its `keep` fraction of smallest distances
// (1: all of them).
double SymmetricRmsDistance(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                            const Rigid3& target_from_source, double keep = 1.0);

struct AlignOptions {
  double icp_max_distance_mm = 0;  // 0: 2 % of the target's bounding-box diagonal
  int icp_iterations = 50;
  int hypothesis_icp_iterations = 10;
  size_t max_points = 5000;  // larger sets are subsampled evenly for the search
  double score_keep_fraction = 0.85;  // as PrototypeRegistrationOptions: a partial scan is judged by what it has
  bool Check() const {
    return icp_max_distance_mm >= 0 && icp_iterations > 0 && hypothesis_icp_iterations > 0 && max_points >= 10 &&
           score_keep_fraction > 0 && score_keep_fraction <= 1;
  }
};

struct AlignResult {
  Rigid3 target_from_source;
  double rmse = 0;           // ICP inlier RMSE (mm)
  double fitness = 0;        // ICP inlier fraction
  double symmetric_rms = 0;  // mm
  int iterations = 0;
  int hypothesis = 0;
};

// PCA + ICP: principal frames of both sets, the 4 axis-flip hypotheses each refined by a short ICP and scored by
// symmetric RMS, then point-to-plane ICP from the best.
StatusOr<AlignResult> AlignPointSets(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                     const AlignOptions& options = {});

// Colours for per-vertex distances: blue (0) through green to red (>= max_mm).
std::vector<Eigen::Vector3f> DistanceColors(const std::vector<double>& distances_mm, double max_mm);

}  // namespace twinlabel
