// Mesh readers (VTK legacy, PLY, STL, OBJ through assimp, glTF/GLB through tinygltf): the first byte picks the
// suffix, the rest is the file.
#include "assets/mesh_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kSuffixes[] = {".vtk", ".ply", ".stl", ".obj", ".gltf", ".glb", ".off"};
  const std::string name = std::string("input") + kSuffixes[data[0] % 7];
  const std::string path = twinlabel::fuzz::WriteInput(name, data + 1, size - 1);
  auto mesh = twinlabel::LoadMesh(path);
  if (mesh.ok()) (void)mesh->Bounds();
  (void)twinlabel::LoadPointCloud(path);
  return 0;
}
