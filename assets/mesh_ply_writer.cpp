// PLY writer (binary little-endian or ASCII) with optional per-vertex normals and uchar RGB colours.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <string>
#include <vector>

#include "assets/mesh_io.h"

namespace twinlabel {
namespace {

uint8_t ToByte(float v) {
  if (!std::isfinite(v)) return 0;
  return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

template <typename T>
void Put(std::vector<char>* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // PLY binary_little_endian; every supported host is little-endian
  out->insert(out->end(), bytes, bytes + sizeof(T));
}

}  // namespace

Status SavePly(const std::string& path, const TriangleMesh& mesh, bool binary) {
  if (Status s = mesh.Validate(false); !s.ok()) return s.WithContext("cannot save " + path);
  const bool normals = !mesh.normals.empty();
  const bool colors = !mesh.colors.empty();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot create the file (check the folder exists and is writable)").WithContext(path);
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment twinlabel units mm\n"
      << "element vertex " << mesh.positions.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "element face " << mesh.faces.size() << "\n"
      << "property list uchar int vertex_indices\nend_header\n";
  if (binary) {
    std::vector<char> buffer;
    buffer.reserve(mesh.positions.size() * 27 + mesh.faces.size() * 13);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      for (int c = 0; c < 3; ++c) Put(&buffer, mesh.positions[i][c]);
      if (normals)
        for (int c = 0; c < 3; ++c) Put(&buffer, mesh.normals[i][c]);
      if (colors)
        for (int c = 0; c < 3; ++c) Put(&buffer, ToByte(mesh.colors[i][c]));
    }
    for (const auto& f : mesh.faces) {
      Put(&buffer, static_cast<uint8_t>(3));
      for (int c = 0; c < 3; ++c) Put(&buffer, static_cast<int32_t>(f[c]));
    }
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  } else {
    out << std::setprecision(9);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const auto& p = mesh.positions[i];
      out << p.x() << ' ' << p.y() << ' ' << p.z();
      if (normals) out << ' ' << mesh.normals[i].x() << ' ' << mesh.normals[i].y() << ' ' << mesh.normals[i].z();
      if (colors)
        for (int c = 0; c < 3; ++c) out << ' ' << static_cast<int>(ToByte(mesh.colors[i][c]));
      out << '\n';
    }
    for (const auto& f : mesh.faces) out << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  }
  out.close();
  if (!out) return Status::Error("writing failed (disk full?)").WithContext(path);
  return Status::Ok();
}

}  // namespace twinlabel
