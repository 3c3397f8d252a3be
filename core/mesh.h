#pragma once
// Triangle meshes in millimetres, in the frame of the twin they belong to.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "core/status.h"

namespace twinlabel {

// Axis-aligned bounding box (mm). Empty when min > max.
struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-1e300);
  bool Empty() const { return (min.array() > max.array()).any(); }
  Eigen::Vector3d Size() const { return Empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
  Eigen::Vector3d Center() const { return 0.5 * (min + max); }
  double Diagonal() const { return Size().norm(); }
  void Extend(const Eigen::Vector3d& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
};

// Indexed triangle mesh. positions and faces are required; normals, colors (RGB 0-1) and uvs are either empty
// or have one entry per vertex.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3f> colors;
  std::vector<Eigen::Vector2f> uvs;
  std::vector<std::array<uint32_t, 3>> faces;

  size_t NumVertices() const { return positions.size(); }
  size_t NumFaces() const { return faces.size(); }
  // Rejects non-finite coordinates, out-of-range indices, wrongly sized attributes; zero faces when required.
  Status Validate(bool require_faces = true) const;
  // Area-weighted vertex normals from the faces (outward for counter-clockwise faces seen from outside).
  void ComputeVertexNormals();
  BoundingBox Bounds() const;
  double SurfaceArea() const;
  // Signed volume by the divergence theorem (mm^3); positive for a closed, outward-oriented mesh.
  double SignedVolume() const;
  // Centre of mass of the enclosed solid for closed meshes (volume-weighted), else the area-weighted surface centroid.
  Eigen::Vector3d Centroid() const;
  // True when every edge is shared by exactly two faces.
  bool IsWatertight() const;
  // True when the mesh is closed and consistently wound outward: every directed edge a->b occurs in exactly one
  // face and its reverse b->a in exactly one other, and the signed volume is positive. Seen from outside, its back
  // faces then lie behind its front faces, so a renderer may skip them without changing any pixel.
  bool IsClosedOutward() const;
  // Uniform samples on the surface by area; deterministic for a seed. normals_out, when given, gets face normals.
  std::vector<Eigen::Vector3d> SamplePoints(size_t count, uint32_t seed,
                                            std::vector<Eigen::Vector3d>* normals_out = nullptr) const;
  // Applies p -> scale * p (used for unit fixes) and keeps normals.
  void Scale(double scale);
  // Appends another mesh (indices shifted). Attributes present in only one mesh are dropped.
  void Append(const TriangleMesh& other);
};

}  // namespace twinlabel
