#pragma once
// Fast Point Feature Histograms (Rusu et al. 2009): a rotation-invariant 33-bin descriptor of the surface shape
// around each point, from the angles between its normal and its neighbours' normals.
#include <Eigen/Core>
#include <array>
#include <vector>

namespace twinlabel {

// Three 11-bin histograms (alpha, phi, theta), each summing to 100; all zero when the point had too few neighbours.
using FpfhFeature = std::array<float, 33>;

struct FpfhOptions {
  double radius_mm = 15.0;  // neighbourhood radius (about 5 voxel sizes of the cloud)
  int min_neighbours = 5;   // fewer neighbours than this: the feature is left empty (all zero)
  bool Check() const { return radius_mm > 0 && min_neighbours >= 1; }
};

// Point-pair angles of Rusu's Darboux frame between (p1, n1) and (p2, n2), unit normals: alpha and phi in
// [-1, 1] (cosines), theta in [-pi, pi]. The pair is ordered so that the result does not depend on which point
// comes first.
Eigen::Vector3d PairFeature(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                            const Eigen::Vector3d& n2);

// One feature per point; normals are unit vectors, one per point (throws otherwise).
std::vector<FpfhFeature> ComputeFpfh(const std::vector<Eigen::Vector3d>& points,
                                     const std::vector<Eigen::Vector3d>& normals, const FpfhOptions& options);

// True when the feature was computed (the point had enough neighbours).
bool IsValidFeature(const FpfhFeature& f);

}  // namespace twinlabel
