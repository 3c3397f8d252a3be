#include "tracking/outlier_filter.h"

#include <algorithm>
#include <numeric>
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

std::vector<bool> LargestClusterFlags(const std::vector<Eigen::Vector3d>& points, double link_mm) {
  if (!(link_mm > 0)) throw std::invalid_argument("LargestClusterFlags: link distance must be positive");
  std::vector<bool> keep(points.size(), false);
  if (points.empty()) return keep;
  // Union-find over the radius graph, with path halving.
  std::vector<uint32_t> parent(points.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const Point3Tree tree(points);
  std::vector<std::pair<uint32_t, double>> near;
  for (uint32_t i = 0; i < points.size(); ++i) {
    tree.Radius(points[i].data(), link_mm * link_mm, &near);
    for (const auto& [j, d2] : near) {
      const uint32_t a = find(i), b = find(j);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<uint32_t> size(points.size(), 0);
  for (uint32_t i = 0; i < points.size(); ++i) ++size[find(i)];
  const auto largest = static_cast<uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  for (uint32_t i = 0; i < points.size(); ++i) keep[i] = find(i) == largest;
  return keep;
}

}  // namespace twinlabel
