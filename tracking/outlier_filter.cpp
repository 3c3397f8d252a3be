#include "tracking/outlier_filter.h"

#include <stdexcept>

#include "tracking/point_kdtree.h"

namespace twinlabel {

std::vector<bool> DensePointFlags(const std::vector<Eigen::Vector3d>& points, double radius_mm, int min_neighbours) {
  if (!(radius_mm > 0)) throw std::invalid_argument("RemoveSparsePoints: radius must be positive");
  std::vector<bool> keep(points.size(), true);
  if (min_neighbours <= 0 || points.empty()) return keep;
  const Point3Tree tree(points);
  const size_t wanted = static_cast<size_t>(min_neighbours) + 1;  // the point finds itself
  for (size_t i = 0; i < points.size(); ++i)
    keep[i] = tree.CountWithin(points[i].data(), radius_mm * radius_mm, wanted) >= wanted;
  return keep;
}

std::vector<Eigen::Vector3d> RemoveSparsePoints(const std::vector<Eigen::Vector3d>& points, double radius_mm,
                                                int min_neighbours) {
  const std::vector<bool> keep = DensePointFlags(points, radius_mm, min_neighbours);
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    if (keep[i]) kept.push_back(points[i]);
  return kept;
}

}  // namespace twinlabel
