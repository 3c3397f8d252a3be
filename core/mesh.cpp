#include "core/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace twinlabel {
namespace {

template <typename Vec>
bool AllFinite(const std::vector<Vec>& values, size_t* bad_index) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!values[i].allFinite()) {
      *bad_index = i;
      return false;
    }
  }
  return true;
}

template <typename Vec>
Status CheckAttribute(const std::vector<Vec>& values, size_t num_vertices, const char* name) {
  if (values.empty()) return Status::Ok();
  if (values.size() != num_vertices) {
    return Status::Error(std::string(name) + " has " + std::to_string(values.size()) + " entries but the mesh has " +
                         std::to_string(num_vertices) + " vertices (must be empty or one per vertex)");
  }
  size_t bad = 0;
  if (!AllFinite(values, &bad))
    return Status::Error(std::string(name) + " of vertex " + std::to_string(bad) + " is not finite (NaN or inf)");
  return Status::Ok();
}

Eigen::Vector3d Vertex(const TriangleMesh& mesh, uint32_t index) { return mesh.positions[index].cast<double>(); }

// Uniform double in [0, 1) from 53 random bits; the same sequence on every platform for a seed.
double UniformUnit(std::mt19937& gen) {
  const uint64_t a = gen() >> 5;  // 27 bits
  const uint64_t b = gen() >> 6;  // 26 bits
  return (static_cast<double>(a) * 67108864.0 + static_cast<double>(b)) * (1.0 / 9007199254740992.0);
}

}  // namespace

Status TriangleMesh::Validate(bool require_faces) const {
  if (require_faces && faces.empty()) return Status::Error("mesh has no faces (triangles)");
  if (positions.empty() && !faces.empty()) return Status::Error("mesh has faces but no vertices");
  size_t bad = 0;
  if (!AllFinite(positions, &bad))
    return Status::Error("vertex " + std::to_string(bad) + " has a non-finite coordinate (NaN or inf)");
  if (Status s = CheckAttribute(normals, positions.size(), "normals"); !s.ok()) return s;
  if (Status s = CheckAttribute(colors, positions.size(), "colors"); !s.ok()) return s;
  if (Status s = CheckAttribute(uvs, positions.size(), "uvs"); !s.ok()) return s;
  const size_t n = positions.size();
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] >= n) {
        return Status::Error("face " + std::to_string(f) + " refers to vertex " + std::to_string(faces[f][k]) +
                             " but the mesh has only " + std::to_string(n) + " vertices");
      }
    }
  }
  return Status::Ok();
}

void TriangleMesh::ComputeVertexNormals() {
  std::vector<Eigen::Vector3d> sum(positions.size(), Eigen::Vector3d::Zero());
  for (const auto& f : faces) {
    const Eigen::Vector3d p0 = Vertex(*this, f[0]);
    // Twice the face area times the unit normal: area weighting for free.
    const Eigen::Vector3d n = (Vertex(*this, f[1]) - p0).cross(Vertex(*this, f[2]) - p0);
    for (int k = 0; k < 3; ++k) sum[f[k]] += n;
  }
  normals.resize(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const double len = sum[i].norm();
    normals[i] = len > 0 ? Eigen::Vector3f((sum[i] / len).cast<float>()) : Eigen::Vector3f::Zero();
  }
}

BoundingBox TriangleMesh::Bounds() const {
  BoundingBox box;
  for (const auto& p : positions) box.Extend(p.cast<double>());
  return box;
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (const auto& f : faces) {
    const Eigen::Vector3d p0 = Vertex(*this, f[0]);
    area += 0.5 * (Vertex(*this, f[1]) - p0).cross(Vertex(*this, f[2]) - p0).norm();
  }
  return area;
}

double TriangleMesh::SignedVolume() const {
  // Sum of signed tetrahedra (origin, p0, p1, p2); relative to the first vertex to limit cancellation.
  if (positions.empty()) return 0;
  const Eigen::Vector3d origin = positions[0].cast<double>();
  double volume = 0;
  for (const auto& f : faces) {
    const Eigen::Vector3d a = Vertex(*this, f[0]) - origin;
    const Eigen::Vector3d b = Vertex(*this, f[1]) - origin;
    const Eigen::Vector3d c = Vertex(*this, f[2]) - origin;
    volume += a.dot(b.cross(c));
  }
  return volume / 6.0;
}

Eigen::Vector3d TriangleMesh::Centroid() const {
  if (positions.empty()) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d origin = positions[0].cast<double>();
  if (IsWatertight()) {
    double volume = 0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (const auto& f : faces) {
      const Eigen::Vector3d a = Vertex(*this, f[0]) - origin;
      const Eigen::Vector3d b = Vertex(*this, f[1]) - origin;
      const Eigen::Vector3d c = Vertex(*this, f[2]) - origin;
      const double v = a.dot(b.cross(c));  // 6x the tetra volume; the tetra's centroid is (a + b + c) / 4
      volume += v;
      moment += v * (a + b + c);
    }
    const double scale = Bounds().Diagonal();
    if (std::abs(volume) > 1e-12 * scale * scale * scale) return origin + moment / (4.0 * volume);
  }
  double area = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const auto& f : faces) {
    const Eigen::Vector3d a = Vertex(*this, f[0]) - origin;
    const Eigen::Vector3d b = Vertex(*this, f[1]) - origin;
    const Eigen::Vector3d c = Vertex(*this, f[2]) - origin;
    const double w = (b - a).cross(c - a).norm();
    area += w;
    moment += w * (a + b + c);
  }
  if (area > 0) return origin + moment / (3.0 * area);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : positions) mean += p.cast<double>();
  return mean / static_cast<double>(positions.size());
}

namespace {
// Every face's three edges as sorted 64-bit keys, directed (a << 32 | b in the face's winding) or undirected
// (smaller index first). False for an empty mesh or a degenerate face (its edges are not proper manifold edges).
bool SortedEdgeKeys(const TriangleMesh& mesh, bool directed, std::vector<uint64_t>* keys) {
  if (mesh.faces.empty()) return false;
  keys->clear();
  keys->reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = f[k], b = f[(k + 1) % 3];
      if (a == b) return false;
      keys->push_back(directed || a < b ? (a << 32) | b : (b << 32) | a);
    }
  }
  std::sort(keys->begin(), keys->end());
  return true;
}
}  // namespace

bool TriangleMesh::IsWatertight() const {
  std::vector<uint64_t> edges;
  if (!SortedEdgeKeys(*this, false, &edges)) return false;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return true;
}

bool TriangleMesh::IsClosedOutward() const {
  std::vector<uint64_t> directed;
  if (!SortedEdgeKeys(*this, true, &directed)) return false;
  for (size_t i = 0; i < directed.size(); ++i) {
    if (i + 1 < directed.size() && directed[i + 1] == directed[i]) return false;  // an edge wound twice one way
    const uint64_t reverse = (directed[i] << 32) | (directed[i] >> 32);
    if (!std::binary_search(directed.begin(), directed.end(), reverse)) return false;  // open, or wound inconsistently
  }
  return SignedVolume() > 0;
}

std::vector<Eigen::Vector3d> TriangleMesh::SamplePoints(size_t count, uint32_t seed,
                                                        std::vector<Eigen::Vector3d>* normals_out) const {
  std::vector<Eigen::Vector3d> points;
  if (normals_out) normals_out->clear();
  std::vector<double> cumulative(faces.size());
  double total = 0;
  for (size_t f = 0; f < faces.size(); ++f) {
    const Eigen::Vector3d p0 = Vertex(*this, faces[f][0]);
    total += (Vertex(*this, faces[f][1]) - p0).cross(Vertex(*this, faces[f][2]) - p0).norm();
    cumulative[f] = total;
  }
  if (count == 0 || !(total > 0)) return points;
  points.reserve(count);
  if (normals_out) normals_out->reserve(count);
  std::mt19937 gen(seed);
  for (size_t i = 0; i < count; ++i) {
    const double pick = UniformUnit(gen) * total;
    size_t f = static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    f = std::min(f, faces.size() - 1);
    const Eigen::Vector3d a = Vertex(*this, faces[f][0]);
    const Eigen::Vector3d b = Vertex(*this, faces[f][1]);
    const Eigen::Vector3d c = Vertex(*this, faces[f][2]);
    // Uniform point in a triangle: (1 - sqrt(r1)) a + sqrt(r1) (1 - r2) b + sqrt(r1) r2 c.
    const double s = std::sqrt(UniformUnit(gen));
    const double r2 = UniformUnit(gen);
    points.push_back((1 - s) * a + s * (1 - r2) * b + s * r2 * c);
    if (normals_out) normals_out->push_back((b - a).cross(c - a).normalized());
  }
  return points;
}

void TriangleMesh::Scale(double scale) {
  if (!std::isfinite(scale) || scale == 0.0)
    throw std::invalid_argument("TriangleMesh::Scale needs a finite, non-zero factor, got " + std::to_string(scale));
  for (auto& p : positions) p = (p.cast<double>() * scale).cast<float>();
  // A negative factor is a point reflection: the outward direction of the reflected surface is -n.
  if (scale < 0)
    for (auto& n : normals) n = -n;
}

void TriangleMesh::Append(const TriangleMesh& other) {
  // An empty mesh has every attribute vacuously, so appending to it keeps all of other's attributes.
  const bool self_empty = positions.empty();
  const bool other_empty = other.positions.empty();
  const uint32_t offset = static_cast<uint32_t>(positions.size());
  auto merge = [&](auto& mine, const auto& theirs) {
    const bool mine_has = self_empty || !mine.empty();
    const bool theirs_has = other_empty || !theirs.empty();
    if (mine_has && theirs_has) {
      mine.insert(mine.end(), theirs.begin(), theirs.end());
    } else {
      mine.clear();
    }
  };
  merge(normals, other.normals);
  merge(colors, other.colors);
  merge(uvs, other.uvs);
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  faces.reserve(faces.size() + other.faces.size());
  for (const auto& f : other.faces) faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
}

}  // namespace twinlabel
