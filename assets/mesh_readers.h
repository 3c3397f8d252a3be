#pragma once
// Format readers behind LoadMeshParts / LoadPointCloud (assets-internal). Each returns the parts of one file in
// file coordinates (taken as mm), node transforms applied, with a message naming the file on failure. Faceless
// parts are returned only when `allow_points` is set (point clouds).
#include <cstddef>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "assets/mesh_io.h"

namespace twinlabel::internal {

// Upper bound on any element count read from a file (vertices, faces, indices) before allocating.
inline constexpr size_t kMaxMeshElements = size_t{1} << 28;

// STL/OBJ/PLY/FBX/DAE/3MF/OFF... through assimp.
StatusOr<std::vector<MeshPart>> ReadAssimpParts(const std::string& path, bool allow_points);
// glTF 2.0 (.gltf/.glb) through tinygltf: one part per TRIANGLES/STRIP/FAN primitive instance in the scene.
StatusOr<std::vector<MeshPart>> ReadGltfParts(const std::string& path, bool allow_points);
// PLY, ASCII or binary (either byte order); one part with vertex normals, colours and uvs when present.
StatusOr<std::vector<MeshPart>> ReadPlyParts(const std::string& path, bool allow_points);
// VTK legacy POLYDATA, ASCII or BINARY (big-endian), old and 5.1 cell layouts; one part.
StatusOr<std::vector<MeshPart>> ReadVtkParts(const std::string& path, bool allow_points);
// Text point list, one "x y z [nx ny nz]" per line; '#' starts a comment.
StatusOr<TriangleMesh> ReadXyzPoints(const std::string& path);

// Reads the whole file and runs a one-part text/binary parser on it: `Parser(bytes, path).Parse(allow_points)`
// returning StatusOr<MeshPart> (the PLY and VTK readers).
template <typename Parser>
StatusOr<std::vector<MeshPart>> ParseWholeFile(const std::string& path, bool allow_points) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("cannot open the file").WithContext(path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  Parser parser(buffer.str(), path);
  StatusOr<MeshPart> part = parser.Parse(allow_points);
  if (!part.ok()) return part.status();
  std::vector<MeshPart> parts;
  parts.push_back(std::move(part).value());
  return parts;
}

// Lower-case extension with the dot (".stl"); empty when none.
std::string LowerExtension(const std::string& path);

}  // namespace twinlabel::internal
