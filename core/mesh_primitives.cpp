#include "core/mesh_primitives.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

namespace twinlabel {

TriangleMesh MakeBox(const Eigen::Vector3d& size) {
  TriangleMesh mesh;
  const Eigen::Vector3d h = 0.5 * size;
  for (int i = 0; i < 8; ++i) {
    mesh.positions.emplace_back(Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                                                (i & 4) ? h.z() : -h.z()).cast<float>());
  }
  // Vertex bit 0 = +x, bit 1 = +y, bit 2 = +z; each quad listed counter-clockwise from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.push_back({uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])});
    mesh.faces.push_back({uint32_t(q[0]), uint32_t(q[2]), uint32_t(q[3])});
  }
  return mesh;
}

TriangleMesh MakeUvSphere(double radius, int slices, int stacks) {
  if (slices < 3 || stacks < 2) throw std::invalid_argument("MakeUvSphere needs slices >= 3 and stacks >= 2");
  TriangleMesh mesh;
  mesh.positions.emplace_back(0.f, 0.f, static_cast<float>(radius));
  for (int i = 1; i < stacks; ++i) {
    const double theta = M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double phi = 2 * M_PI * j / slices;
      mesh.positions.emplace_back(Eigen::Vector3d(radius * std::sin(theta) * std::cos(phi),
                                                  radius * std::sin(theta) * std::sin(phi),
                                                  radius * std::cos(theta)).cast<float>());
    }
  }
  mesh.positions.emplace_back(0.f, 0.f, static_cast<float>(-radius));
  const uint32_t south = static_cast<uint32_t>(mesh.positions.size() - 1);
  auto ring = [&](int i, int j) { return static_cast<uint32_t>(1 + (i - 1) * slices + (j % slices)); };
  for (int j = 0; j < slices; ++j) mesh.faces.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      mesh.faces.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.faces.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < slices; ++j) mesh.faces.push_back({ring(stacks - 1, j), south, ring(stacks - 1, j + 1)});
  return mesh;
}

TriangleMesh MakeEllipsoid(const Eigen::Vector3d& radii, int frequency) {
  if (frequency < 1) throw std::invalid_argument("MakeEllipsoid needs frequency >= 1");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::array<Eigen::Vector3d, 12> ico = {
      Eigen::Vector3d(-1, t, 0), Eigen::Vector3d(1, t, 0),   Eigen::Vector3d(-1, -t, 0), Eigen::Vector3d(1, -t, 0),
      Eigen::Vector3d(0, -1, t), Eigen::Vector3d(0, 1, t),   Eigen::Vector3d(0, -1, -t), Eigen::Vector3d(0, 1, -t),
      Eigen::Vector3d(t, 0, -1), Eigen::Vector3d(t, 0, 1),   Eigen::Vector3d(-t, 0, -1), Eigen::Vector3d(-t, 0, 1)};
  const int ico_faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  const int n = frequency;
  TriangleMesh mesh;
  // A lattice point is identified by its integer weights on the icosahedron's corners, so points on shared
  // edges and corners are created once and the mesh stays watertight.
  using Key = std::array<std::pair<int, int>, 3>;
  std::map<Key, uint32_t> index_of;
  auto vertex = [&](const int corner[3], int wa, int wb, int wc) -> uint32_t {
    std::array<std::pair<int, int>, 3> parts = {std::make_pair(corner[0], wa), std::make_pair(corner[1], wb),
                                                std::make_pair(corner[2], wc)};
    for (auto& p : parts)
      if (p.second == 0) p = {-1, 0};
    std::sort(parts.begin(), parts.end());
    auto [it, inserted] = index_of.try_emplace(parts, static_cast<uint32_t>(mesh.positions.size()));
    if (inserted) {
      const Eigen::Vector3d p = (wa * ico[corner[0]] + wb * ico[corner[1]] + wc * ico[corner[2]]).normalized();
      mesh.positions.emplace_back(p.cwiseProduct(radii).cast<float>());
    }
    return it->second;
  };
  for (const auto& f : ico_faces) {
    // Point (i, j) has weights (n - i - j, i, j) on corners (f0, f1, f2).
    auto at = [&](int i, int j) { return vertex(f, n - i - j, i, j); };
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i + j < n; ++i) {
        mesh.faces.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < n) mesh.faces.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  }
  return mesh;
}

}  // namespace twinlabel
