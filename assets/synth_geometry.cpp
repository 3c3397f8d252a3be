#include "assets/synth_geometry.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace twinlabel {
namespace {

uint64_t EdgeKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(a) << 32) | b;
}

}  // namespace

TriangleMesh MakeIcosphere(int subdivisions) {
  if (subdivisions < 0 || subdivisions > 7) throw std::invalid_argument("MakeIcosphere: subdivisions out of range");
  TriangleMesh mesh;
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  const float base[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& v : base) mesh.positions.push_back(Eigen::Vector3f(v[0], v[1], v[2]).normalized());
  mesh.faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<uint64_t, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const uint64_t key = EdgeKey(a, b);
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      const uint32_t index = static_cast<uint32_t>(mesh.positions.size());
      mesh.positions.push_back((mesh.positions[a] + mesh.positions[b]).normalized());
      midpoints.emplace(key, index);
      return index;
    };
    std::vector<std::array<uint32_t, 3>> faces;
    faces.reserve(mesh.faces.size() * 4);
    for (const auto& f : mesh.faces) {
      const uint32_t ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      faces.push_back({f[0], ab, ca});
      faces.push_back({f[1], bc, ab});
      faces.push_back({f[2], ca, bc});
      faces.push_back({ab, bc, ca});
    }
    mesh.faces = std::move(faces);
  }
  return mesh;
}

void WarpVertices(TriangleMesh* mesh, const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& warp) {
  for (auto& p : mesh->positions) p = warp(p);
  mesh->normals.clear();
}

std::vector<Eigen::Vector3d> SampleSpline(const std::vector<Eigen::Vector3d>& control_points, double spacing_mm) {
  if (control_points.size() < 2) throw std::invalid_argument("SampleSpline: needs two control points");
  if (!(spacing_mm > 0)) throw std::invalid_argument("SampleSpline: spacing must be positive");
  // Dense Catmull-Rom samples (end points duplicated as phantom neighbours), then arc-length resampling.
  std::vector<Eigen::Vector3d> dense;
  const int n = static_cast<int>(control_points.size());
  const int per_segment = 64;
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::Vector3d& p0 = control_points[std::max(i - 1, 0)];
    const Eigen::Vector3d& p1 = control_points[i];
    const Eigen::Vector3d& p2 = control_points[i + 1];
    const Eigen::Vector3d& p3 = control_points[std::min(i + 2, n - 1)];
    for (int k = 0; k < per_segment; ++k) {
      const double s = static_cast<double>(k) / per_segment, s2 = s * s, s3 = s2 * s;
      dense.push_back(0.5 * (2 * p1 + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s2 +
                             (-p0 + 3 * p1 - 3 * p2 + p3) * s3));
    }
  }
  dense.push_back(control_points.back());
  std::vector<double> arc(dense.size(), 0.0);
  for (size_t i = 1; i < dense.size(); ++i) arc[i] = arc[i - 1] + (dense[i] - dense[i - 1]).norm();
  const double length = arc.back();
  const int count = std::max(2, static_cast<int>(std::ceil(length / spacing_mm)) + 1);
  std::vector<Eigen::Vector3d> out;
  out.reserve(count);
  size_t j = 0;
  for (int k = 0; k < count; ++k) {
    const double target = length * k / (count - 1);
    while (j + 2 < arc.size() && arc[j + 1] < target) ++j;
    const double span = arc[j + 1] - arc[j];
    const double u = span > 0 ? std::clamp((target - arc[j]) / span, 0.0, 1.0) : 0.0;
    out.push_back(dense[j] + u * (dense[j + 1] - dense[j]));
  }
  return out;
}

TriangleMesh MakeTube(const std::vector<Eigen::Vector3d>& centreline, const std::function<double(double)>& radius_at,
                      int sides) {
  const int n = static_cast<int>(centreline.size());
  if (n < 2 || sides < 3) throw std::invalid_argument("MakeTube: needs two centreline points and three sides");
  std::vector<Eigen::Vector3d> tangents(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = centreline[std::min(i + 1, n - 1)] - centreline[std::max(i - 1, 0)];
    if (d.norm() < 1e-12) throw std::invalid_argument("MakeTube: repeated centreline points");
    tangents[i] = d.normalized();
  }
  // Rotation-minimising frames by parallel transport of the first normal.
  std::vector<Eigen::Vector3d> normals(n);
  Eigen::Vector3d seed = std::abs(tangents[0].x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  normals[0] = (seed - seed.dot(tangents[0]) * tangents[0]).normalized();
  for (int i = 1; i < n; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(tangents[i - 1], tangents[i]);
    Eigen::Vector3d m = q * normals[i - 1];
    normals[i] = (m - m.dot(tangents[i]) * tangents[i]).normalized();
  }
  std::vector<double> arc(n, 0.0);
  for (int i = 1; i < n; ++i) arc[i] = arc[i - 1] + (centreline[i] - centreline[i - 1]).norm();
  TriangleMesh mesh;
  mesh.positions.reserve(static_cast<size_t>(n) * sides + 2);
  for (int i = 0; i < n; ++i) {
    const double r = radius_at(arc[i] / arc.back());
    const Eigen::Vector3d& N = normals[i];
    const Eigen::Vector3d B = tangents[i].cross(N);  // (N, B, T) right-handed: N x B = T
    for (int j = 0; j < sides; ++j) {
      const double a = 2.0 * M_PI * j / sides;
      mesh.positions.push_back((centreline[i] + r * (std::cos(a) * N + std::sin(a) * B)).cast<float>());
    }
  }
  auto ring = [sides](int i, int j) { return static_cast<uint32_t>(i * sides + (j % sides)); };
  for (int i = 0; i + 1 < n; ++i) {
    for (int j = 0; j < sides; ++j) {
      const uint32_t a = ring(i, j), b = ring(i, j + 1), c = ring(i + 1, j), d = ring(i + 1, j + 1);
      mesh.faces.push_back({a, b, c});
      mesh.faces.push_back({b, d, c});
    }
  }
  const uint32_t start = static_cast<uint32_t>(mesh.positions.size());
  mesh.positions.push_back(centreline.front().cast<float>());
  const uint32_t end = start + 1;
  mesh.positions.push_back(centreline.back().cast<float>());
  for (int j = 0; j < sides; ++j) {
    mesh.faces.push_back({start, ring(0, j + 1), ring(0, j)});
    mesh.faces.push_back({end, ring(n - 1, j), ring(n - 1, j + 1)});
  }
  return mesh;
}

TriangleMesh MakeCylinderX(double radius, double length, int sides, int segments) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i <= segments; ++i) line.emplace_back(length * i / segments, 0.0, 0.0);
  return MakeTube(line, [radius](double) { return radius; }, sides);
}

bool PointInsideMesh(const TriangleMesh& mesh, const Eigen::Vector3d& point) {
  // Moller-Trumbore crossings along a direction unlikely to graze edges of regular meshes.
  const Eigen::Vector3d dir = Eigen::Vector3d(0.5773, 0.6112, 0.5412).normalized();
  int crossings = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d v0 = mesh.positions[f[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.positions[f[1]].cast<double>() - v0;
    const Eigen::Vector3d e2 = mesh.positions[f[2]].cast<double>() - v0;
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = point - v0;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

double MinVertexDistance(const TriangleMesh& mesh, const Eigen::Vector3d& point) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : mesh.positions) best = std::min(best, (p.cast<double>() - point).squaredNorm());
  return std::sqrt(best);
}

void TranslateMesh(TriangleMesh* mesh, const Eigen::Vector3d& offset) {
  const Eigen::Vector3f o = offset.cast<float>();
  for (auto& p : mesh->positions) p += o;
}

size_t CountBadEdges(const TriangleMesh& mesh) {
  // Directed edge counts: a closed oriented manifold uses each directed edge once and its reverse once.
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  size_t bad = 0;
  for (const auto& [edge, count] : directed) {
    auto it = directed.find({edge.second, edge.first});
    if (count != 1 || it == directed.end() || it->second != 1) ++bad;
  }
  return bad;
}

}  // namespace twinlabel
