// Mesh file dispatch by extension, validation and merging of parts; point-cloud loading.
#include "assets/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "assets/mesh_readers.h"

namespace twinlabel {
namespace internal {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

StatusOr<TriangleMesh> ReadXyzPoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open the file").WithContext(path);
  TriangleMesh cloud;
  std::string line;
  size_t line_number = 0;
  int columns = -1;
  while (std::getline(in, line)) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    for (char& c : line)
      if (c == ',' || c == ';') c = ' ';
    std::istringstream fields(line);
    std::vector<double> v;
    std::string token;
    while (fields >> token) {
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0')
        return Status::Error("line " + std::to_string(line_number) + ": '" + token + "' is not a number")
            .WithContext(path);
      v.push_back(value);
    }
    if (v.empty()) continue;
    if (v.size() != 3 && v.size() != 6)
      return Status::Error("line " + std::to_string(line_number) + " has " + std::to_string(v.size()) +
                           " numbers; expected 3 (x y z) or 6 (x y z nx ny nz)").WithContext(path);
    if (columns < 0) columns = static_cast<int>(v.size());
    if (static_cast<int>(v.size()) != columns)
      return Status::Error("line " + std::to_string(line_number) + " has a different column count").WithContext(path);
    if (cloud.positions.size() >= kMaxMeshElements) return Status::Error("too many points").WithContext(path);
    cloud.positions.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (columns == 6) cloud.normals.emplace_back(static_cast<float>(v[3]), static_cast<float>(v[4]),
                                                 static_cast<float>(v[5]));
  }
  return cloud;
}

}  // namespace internal

namespace {

Status CheckReadable(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::Error("no such file").WithContext(path);
  if (!std::filesystem::is_regular_file(path, ec)) return Status::Error("not a regular file").WithContext(path);
  return Status::Ok();
}

StatusOr<std::vector<MeshPart>> ReadParts(const std::string& path, bool allow_points) {
  if (Status s = CheckReadable(path); !s.ok()) return s;
  const std::string ext = internal::LowerExtension(path);
  if (ext == ".gltf" || ext == ".glb") return internal::ReadGltfParts(path, allow_points);
  if (ext == ".vtk") return internal::ReadVtkParts(path, allow_points);
  if (ext == ".ply") return internal::ReadPlyParts(path, allow_points);
  if (ext == ".vtp" || ext == ".vtu")
    return Status::Error("VTK XML files are not supported; convert to legacy .vtk or .ply").WithContext(path);
  return internal::ReadAssimpParts(path, allow_points);
}

}  // namespace

StatusOr<std::vector<MeshPart>> LoadMeshParts(const std::string& path) {
  if (internal::LowerExtension(path) == ".xyz")
    return Status::Error("a .xyz file is a point list without faces; load it as a point cloud").WithContext(path);
  StatusOr<std::vector<MeshPart>> parts = ReadParts(path, false);
  if (!parts.ok()) return parts;
  for (MeshPart& part : *parts) {
    if (part.mesh.normals.empty()) part.mesh.ComputeVertexNormals();
    if (Status s = part.mesh.Validate(true); !s.ok())
      return s.WithContext(part.name.empty() ? path : path + " (" + part.name + ")");
  }
  return parts;
}

StatusOr<TriangleMesh> LoadMesh(const std::string& path) {
  StatusOr<std::vector<MeshPart>> parts = LoadMeshParts(path);
  if (!parts.ok()) return parts.status();
  // Parts with different material colours keep them as vertex colours in the merged mesh.
  bool colours_differ = false;
  for (const MeshPart& part : *parts)
    if (part.has_color && !part.color.isApprox(parts->front().color)) colours_differ = true;
  TriangleMesh merged;
  for (MeshPart& part : *parts) {
    if (colours_differ && part.mesh.colors.empty())
      part.mesh.colors.assign(part.mesh.positions.size(), part.color);
    merged.Append(part.mesh);
  }
  return merged;
}

StatusOr<TriangleMesh> LoadPointCloud(const std::string& path) {
  TriangleMesh cloud;
  if (internal::LowerExtension(path) == ".xyz") {
    if (Status s = CheckReadable(path); !s.ok()) return s;
    StatusOr<TriangleMesh> points = internal::ReadXyzPoints(path);
    if (!points.ok()) return points;
    cloud = std::move(points).value();
  } else {
    StatusOr<std::vector<MeshPart>> parts = ReadParts(path, true);
    if (!parts.ok()) return parts.status();
    for (MeshPart& part : *parts) {
      if (part.mesh.normals.empty() && !part.mesh.faces.empty()) part.mesh.ComputeVertexNormals();
      cloud.Append(part.mesh);
    }
    cloud.faces.clear();
    cloud.uvs.clear();
  }
  if (cloud.positions.empty()) return Status::Error("the file has no points").WithContext(path);
  if (Status s = cloud.Validate(false); !s.ok()) return s.WithContext(path);
  return cloud;
}

}  // namespace twinlabel
