#include "tracking/voxel_downsample.h"

#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace twinlabel {
namespace {

struct VoxelKeyHash {
  size_t operator()(const Eigen::Vector3i& k) const {
    return static_cast<size_t>(k.x()) * 73856093u ^ static_cast<size_t>(k.y()) * 19349663u ^
           static_cast<size_t>(k.z()) * 83492791u;
  }
};

struct VoxelKeyEqual {
  bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
};

}  // namespace

VoxelDownsampleResult VoxelDownsample(const std::vector<Eigen::Vector3d>& points, double voxel_mm,
                                      const std::vector<Eigen::Vector3d>& normals) {
  if (!(voxel_mm > 0)) throw std::invalid_argument("VoxelDownsample: voxel size must be positive");
  const bool with_normals = !normals.empty();
  if (with_normals && normals.size() != points.size())
    throw std::invalid_argument("VoxelDownsample: one normal per point needed");
  std::unordered_map<Eigen::Vector3i, size_t, VoxelKeyHash, VoxelKeyEqual> slot;
  slot.reserve(points.size());
  std::vector<Eigen::Vector3d> sum, nsum;
  std::vector<int> count;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3i key(static_cast<int>(std::floor(p.x() / voxel_mm)),
                              static_cast<int>(std::floor(p.y() / voxel_mm)),
                              static_cast<int>(std::floor(p.z() / voxel_mm)));
    auto [it, added] = slot.try_emplace(key, sum.size());
    if (added) {
      sum.push_back(Eigen::Vector3d::Zero());
      nsum.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += p;
    if (with_normals) {
      // Normals of one voxel may come with either sign; align each with the first.
      const Eigen::Vector3d& n = normals[i];
      nsum[it->second] += (count[it->second] > 0 && n.dot(nsum[it->second]) < 0) ? Eigen::Vector3d(-n) : n;
    }
    ++count[it->second];
  }
  VoxelDownsampleResult out;
  out.points.reserve(sum.size());
  for (size_t v = 0; v < sum.size(); ++v) {
    out.points.push_back(sum[v] / count[v]);
    if (with_normals) {
      const double len = nsum[v].norm();
      out.normals.push_back(len > 0 ? Eigen::Vector3d(nsum[v] / len) : Eigen::Vector3d::UnitZ());
    }
  }
  return out;
}

}  // namespace twinlabel
