#pragma once
// Voxel-grid downsampling of point sets (mm): one point per occupied cubic voxel, the mean of the points in it.
#include <Eigen/Core>
#include <vector>

namespace twinlabel {

struct VoxelDownsampleResult {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  // mean normal (re-normalised) per voxel, when normals were given
};

// Downsamples with cubic voxels of edge voxel_mm (> 0; throws otherwise). Output order is the order in which
// voxels are first met in the input, so the result is deterministic. normals, when not empty, has one entry per
// point (throws otherwise).
VoxelDownsampleResult VoxelDownsample(const std::vector<Eigen::Vector3d>& points, double voxel_mm,
                                      const std::vector<Eigen::Vector3d>& normals = {});

}  // namespace twinlabel
