#include "core/mesh_decimation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace twinlabel {
namespace {

// One clustering of `mesh` with `cells` cells along the longest side of its box.
TriangleMesh Cluster(const TriangleMesh& mesh, const BoundingBox& box, int cells, double* cell_size) {
  const Eigen::Vector3d extent = box.max - box.min;
  const double cell = std::max(extent.maxCoeff() / cells, 1e-12);
  *cell_size = cell;
  std::unordered_map<uint64_t, uint32_t> cluster_of_cell;
  cluster_of_cell.reserve(mesh.positions.size() / 2 + 16);
  std::vector<uint32_t> cluster_of_vertex(mesh.positions.size());
  std::vector<Eigen::Vector3d> sums;
  std::vector<uint32_t> counts;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector3d p = mesh.positions[v].cast<double>();
    uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const auto index = static_cast<uint64_t>(std::clamp((p[k] - box.min[k]) / cell, 0.0, double(cells)));
      key = key * (uint64_t(cells) + 2) + index;
    }
    auto [it, inserted] = cluster_of_cell.emplace(key, static_cast<uint32_t>(sums.size()));
    if (inserted) {
      sums.push_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[it->second] += p;
    ++counts[it->second];
    cluster_of_vertex[v] = it->second;
  }
  TriangleMesh out;
  out.positions.resize(sums.size());
  for (size_t c = 0; c < sums.size(); ++c) out.positions[c] = (sums[c] / counts[c]).cast<float>();
  out.faces.reserve(mesh.faces.size() / 4);
  for (const auto& f : mesh.faces) {
    const uint32_t a = cluster_of_vertex[f[0]], b = cluster_of_vertex[f[1]], c = cluster_of_vertex[f[2]];
    if (a != b && b != c && a != c) out.faces.push_back({a, b, c});
  }
  return out;
}

}  // namespace

MeshDecimationResult DecimateByClustering(const TriangleMesh& mesh, const MeshDecimationOptions& options) {
  if (!options.Check()) throw std::invalid_argument("MeshDecimationOptions: target_faces >= 4, max_rounds >= 1");
  MeshDecimationResult result;
  if (mesh.faces.size() <= options.target_faces) {
    result.mesh.positions = mesh.positions;
    result.mesh.faces = mesh.faces;
    result.mesh.normals = mesh.normals;
    if (result.mesh.normals.size() != result.mesh.positions.size()) result.mesh.ComputeVertexNormals();
    return result;
  }
  const BoundingBox box = mesh.Bounds();
  // Faces grow with the square of the grid resolution on a surface (a compact organ gives a few faces per cell
  // of its longest side squared): a first guess, refined below.
  int cells = std::max(2, static_cast<int>(std::sqrt(double(options.target_faces) / 4.0)));
  TriangleMesh best;
  double best_cell = 0;
  int best_cells = 0;
  for (int round = 0; round < options.max_rounds; ++round) {
    double cell = 0;
    TriangleMesh coarse = Cluster(mesh, box, cells, &cell);
    ++result.rounds;
    const size_t faces = coarse.faces.size();
    if (faces <= options.target_faces && faces > best.faces.size()) {
      best = std::move(coarse);
      best_cell = cell;
      best_cells = cells;
    }
    // Within 15 % under the target is close enough; otherwise rescale the grid by the square root of the miss.
    if (faces <= options.target_faces && faces * 100 >= options.target_faces * 85) break;
    const double scale = std::sqrt(double(options.target_faces) / std::max<double>(double(faces), 1.0));
    const int next = std::max(2, static_cast<int>(cells * std::clamp(scale, 0.5, 2.0) * 0.98));
    if (next == cells) break;
    cells = next;
  }
  if (best.faces.empty()) {
    // Every round was over the target: take the coarsest grid that keeps a shape at all.
    double cell = 0;
    best = Cluster(mesh, box, 2, &cell);
    best_cell = cell;
    best_cells = 2;
    ++result.rounds;
  }
  best.ComputeVertexNormals();
  result.mesh = std::move(best);
  result.cell_mm = best_cell;
  result.grid_cells = best_cells;
  return result;
}

}  // namespace twinlabel
