#pragma once
// Mesh files: STL/OBJ/PLY/FBX/DAE/3MF... (assimp), glTF/GLB (tinygltf, node transforms applied), VTK legacy
// POLYDATA (ASCII and binary). Coordinates are taken as mm.
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/status.h"

namespace twinlabel {

// One mesh part of a file with its material colour, when the file has several (glTF primitives, OBJ groups).
struct MeshPart {
  std::string name;
  TriangleMesh mesh;
  bool has_color = false;
  Eigen::Vector3f color = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
};

// All parts of a mesh file, validated (finite, indices in range, at least one face).
StatusOr<std::vector<MeshPart>> LoadMeshParts(const std::string& path);
// All parts merged into one mesh.
StatusOr<TriangleMesh> LoadMesh(const std::string& path);
// A point set (mm): the vertices of any mesh file (faces dropped, normals kept or computed from the faces), a
// faceless PLY/OBJ/VTK, or a .xyz text file with "x y z [nx ny nz]" per line. Rejects non-finite or empty sets.
StatusOr<TriangleMesh> LoadPointCloud(const std::string& path);
// Writes PLY with normals and colours when present.
Status SavePly(const std::string& path, const TriangleMesh& mesh, bool binary = true);

}  // namespace twinlabel
