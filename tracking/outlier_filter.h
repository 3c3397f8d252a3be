#pragma once
// Removal of isolated points (clutter, reconstruction noise) from point sets (mm): a point is kept when enough
// other points lie within a radius of it, as on a sampled surface.
#include <Eigen/Core>
#include <vector>

namespace twinlabel {

// Points with at least min_neighbours other points within radius_mm, in input order. radius_mm > 0 (throws
// otherwise); min_neighbours <= 0 keeps everything.
std::vector<Eigen::Vector3d> RemoveSparsePoints(const std::vector<Eigen::Vector3d>& points, double radius_mm,
                                                int min_neighbours);

// The same test as RemoveSparsePoints, as one flag per input point (true = kept), for callers that carry
// per-point attributes (colours, pixels) alongside the positions.
std::vector<bool> DensePointFlags(const std::vector<Eigen::Vector3d>& points, double radius_mm, int min_neighbours);

}  // namespace twinlabel
