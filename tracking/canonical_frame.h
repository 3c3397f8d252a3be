#pragma once
// Canonical frame of a kidney mesh (mm): origin at the centre of mass, Z along the long inertia axis towards the
// superior pole, X towards the hilum, Y = Z x X (right-handed; left-handed only with the mirror option). Also the
// plain principal-axes frame of any point set, used by PCA + ICP alignment.
//
// Rules:
// - Centre and second moments are volume-weighted when the mesh is watertight, area-weighted otherwise.
// - Z is the eigenvector of the largest variance. Its sign (the superior pole) is the WIDER END: the end whose outer
//   part (|z| between 40 % and 90 % of that end's extent) lies farther from the long axis on average (area-weighted
//   surface samples). On the procedural kidneys the upper pole is the wider one by construction.
// - X points to the hilum: surface samples within a band around the centre along Z are scored by concavity
//   kappa = (mean of the neighbours within a radius - sample) . outward normal / radius (> 0 concave); the concave
//   samples vote with weight kappa, and the weighted mean direction from the long axis is the hilum direction. X is the middle inertia axis
//   signed towards it when the two agree (see the options), else that direction made orthogonal to Z.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct CanonicalFrameOptions {
  // Area-uniform surface samples for the pole and hilum tests.
  int samples = 6000;
  uint32_t seed = 1;
  // Concavity neighbourhood radius, as a fraction of the long half-extent.
  double concavity_radius_fraction = 0.2;
  // Hilum candidates lie within this fraction of the half-extent of the centre, along Z.
  double hilum_band_fraction = 0.45;
  // Variance ratio largest/middle below which the mesh counts as near-spherical (no long axis): an error.
  double min_long_axis_ratio = 1.15;
  // X is the middle inertia axis (signed towards the hilum) when the middle/smallest variance ratio is at least
  // min_width_axis_ratio and the hilum direction lies within max_hilum_to_axis_rad of it; else X is the hilum
  // direction itself, made orthogonal to Z.
  double min_width_axis_ratio = 1.2;
  double max_hilum_to_axis_rad = 0.5236;  // 30 deg
  // For a right kidney compared with a left-kidney prototype: Y = X x Z, a left-handed (mirrored) frame.
  bool mirror = false;
  bool Check() const;
};

struct CanonicalFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // centre of mass in the mesh frame (mm)
  // Columns X (hilum), Y, Z (superior) as unit vectors in the mesh frame; det +1, or -1 when mirrored.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d variances = Eigen::Vector3d::Zero();  // second central moments along X, Y, Z (mm^2)
  bool volume_weighted = false;
  bool mirrored = false;
  Eigen::Vector3d hilum_point = Eigen::Vector3d::Zero();  // concavity-weighted centre of the hilum (mesh frame, mm)
  double hilum_concavity = 0;   // weighted mean kappa of the hilum votes (fraction of the radius; > 0 concave)
  double pole_width_ratio = 1;  // mean distance from the axis, superior end / inferior end (>= 1 by the rule)

  // p_in_canonical = axes^T (p_in_mesh - origin).
  Eigen::Vector3d ToCanonical(const Eigen::Vector3d& p_in_mesh) const { return axes.transpose() * (p_in_mesh - origin); }
  // The same as a rigid transform; throws for a mirrored frame (not a rotation).
  Rigid3 CanonicalFromMesh() const;
};

// Canonical frame of a kidney mesh. Errors for invalid meshes (NaN, bad indices), fewer than 20 vertices or
// 10 faces, zero area, a near-spherical shape and a surface with no concave region near the centre.
StatusOr<CanonicalFrame> ComputeCanonicalFrame(const TriangleMesh& mesh, const CanonicalFrameOptions& options = {});

// Principal axes of a point set (mm): origin at the mean, columns sorted by decreasing variance, made right-handed,
// each sign chosen so that the third moment along it is positive (arbitrary but repeatable).
struct PrincipalFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d variances = Eigen::Vector3d::Zero();
};

// Errors for fewer than 4 points, non-finite values or all points on one line.
StatusOr<PrincipalFrame> ComputePrincipalFrame(const std::vector<Eigen::Vector3d>& points);

// The 4 rotations diag(+-1, +-1, +-1) with det +1, the sign flips between two principal frames.
std::vector<Eigen::Matrix3d> AxisFlipRotations();

}  // namespace twinlabel
