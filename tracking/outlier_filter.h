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

// The largest cluster of points linked through neighbours within link_mm of each other (single linkage), as one
// flag per input point (true = in it). A one-view cloud of an organ is one connected surface; the background seen
// around its rim lies behind a depth step and forms other clusters. link_mm > 0 (throws otherwise).
std::vector<bool> LargestClusterFlags(const std::vector<Eigen::Vector3d>& points, double link_mm);

}  // namespace twinlabel
