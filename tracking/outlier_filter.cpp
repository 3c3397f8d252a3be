#include "tracking/outlier_filter.h"

#include <stdexcept>

#include "tracking/point_kdtree.h"

namespace twinlabel {

std::vector<Eigen::Vector3d> RemoveSparsePoints(const std::vector<Eigen::Vector3d>& points, double radius_mm,
                                                int min_neighbours) {
  if (!(radius_mm > 0)) throw std::invalid_argument("RemoveSparsePoints: radius must be positive");
  if (min_neighbours <= 0 || points.empty()) return points;
  const Point3Tree tree(points);
  std::vector<std::pair<uint32_t, double>> found;
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(points.size());
  for (const auto& p : points) {
    found.clear();
    tree.Radius(p.data(), radius_mm * radius_mm, &found);
    if (static_cast<int>(found.size()) - 1 >= min_neighbours) kept.push_back(p);  // the point finds itself
  }
  return kept;
}

}  // namespace twinlabel
