// glTF 2.0 reader on tinygltf: scene graph traversal with node transforms, every accessor bounds-checked.
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "assets/mesh_readers.h"
#include "core/log.h"

namespace twinlabel::internal {
namespace {

constexpr int kMaxNodeDepth = 128;
constexpr size_t kMaxInstances = 100000;
// Elements of an accessor without a buffer view (implicitly zero): nothing in the file bounds them.
constexpr size_t kMaxBufferlessElements = size_t{1} << 22;

// Textures are not needed for geometry; accepting every image keeps a missing picture from failing the mesh.
bool IgnoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                 void*) {
  return true;
}

class GltfReader {
 public:
  GltfReader(const tinygltf::Model& model, std::string file, bool allow_points)
      : model_(model), file_(std::move(file)), allow_points_(allow_points) {}

  StatusOr<std::vector<MeshPart>> Read();

 private:
  Status Error(const std::string& message) const { return Status::Error(message).WithContext(file_); }

  // Reads accessor `index` as count x components doubles (normalised integers mapped to [0,1] or [-1,1] when
  // `normalise`), checking the accessor, its buffer view and buffer, and any sparse substitution.
  Status ReadAccessor(int index, bool normalise, std::vector<double>* out, int* components, size_t* count) const;
  Status VisitNode(int node, const Eigen::Matrix4d& parent, int depth, std::vector<char>* on_path);
  Status AddMesh(int mesh_index, const Eigen::Matrix4d& world, const std::string& node_name);

  const tinygltf::Model& model_;
  std::string file_;
  bool allow_points_;
  std::vector<MeshPart> parts_;
  size_t instances_ = 0;
  size_t skipped_primitives_ = 0;
};

double ComponentValue(const unsigned char* p, int component_type, bool normalise) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: { double d; std::memcpy(&d, p, 8); return d; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalise ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = static_cast<int8_t>(p[0]);
      return normalise ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v; std::memcpy(&v, p, 2); return normalise ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v; std::memcpy(&v, p, 2); return normalise ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v; std::memcpy(&v, p, 4); return normalise ? v / 4294967295.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v; std::memcpy(&v, p, 4); return v;
    }
    default: return 0.0;
  }
}

// True when [offset, offset + length) lies inside [0, size) without overflow.
bool InRange(uint64_t offset, uint64_t length, uint64_t size) { return offset <= size && length <= size - offset; }

Status GltfReader::ReadAccessor(int index, bool normalise, std::vector<double>* out, int* components,
                                size_t* count) const {
  const std::string what = "accessor " + std::to_string(index);
  if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
    return Error(what + " does not exist (the file has " + std::to_string(model_.accessors.size()) + ")");
  const tinygltf::Accessor& acc = model_.accessors[index];
  const int comp_size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
  const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
  if (comp_size <= 0 || comps <= 0) return Error(what + " has an invalid component type or element type");
  if (acc.count > kMaxMeshElements) return Error(what + " has too many elements (" + std::to_string(acc.count) + ")");
  const uint64_t elem_size = static_cast<uint64_t>(comp_size) * comps;
  *components = comps;
  *count = acc.count;
  auto read_view = [&](int view_index, uint64_t byte_offset, uint64_t n, uint64_t element_bytes,
                       const std::string& label) -> StatusOr<std::pair<const unsigned char*, uint64_t>> {
    if (view_index < 0 || view_index >= static_cast<int>(model_.bufferViews.size()))
      return Error(label + " refers to buffer view " + std::to_string(view_index) + ", which does not exist");
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size()))
      return Error("buffer view " + std::to_string(view_index) + " refers to buffer " +
                   std::to_string(view.buffer) + ", which does not exist");
    const tinygltf::Buffer& buffer = model_.buffers[view.buffer];
    if (!InRange(view.byteOffset, view.byteLength, buffer.data.size()))
      return Error("buffer view " + std::to_string(view_index) + " lies outside buffer " +
                   std::to_string(view.buffer) + " (" + std::to_string(buffer.data.size()) + " bytes)");
    const uint64_t stride = view.byteStride != 0 ? view.byteStride : element_bytes;
    if (stride < element_bytes) return Error(label + ": byte stride " + std::to_string(stride) + " is too small");
    if (n > 0 && (n - 1 > (std::numeric_limits<uint64_t>::max() - element_bytes) / stride ||
                  !InRange(byte_offset, (n - 1) * stride + element_bytes, view.byteLength)))
      return Error(label + " reads past the end of buffer view " + std::to_string(view_index));
    return std::make_pair(buffer.data.data() + view.byteOffset + byte_offset, stride);
  };
  // The element count is checked against the bytes behind it before anything is allocated; an accessor without
  // a buffer view (all zeros, perhaps with sparse values) has no bytes behind it and gets a fixed bound.
  std::pair<const unsigned char*, uint64_t> view(nullptr, 0);
  if (acc.bufferView >= 0) {
    auto checked = read_view(acc.bufferView, acc.byteOffset, acc.count, elem_size, what);
    if (!checked.ok()) return checked.status();
    view = *checked;
  } else if (acc.count > kMaxBufferlessElements) {
    return Error(what + " has no buffer view but " + std::to_string(acc.count) + " elements (at most " +
                 std::to_string(kMaxBufferlessElements) + ")");
  }
  out->assign(acc.count * comps, 0.0);
  if (acc.bufferView >= 0) {
    const auto [base, stride] = view;
    const bool norm = normalise && acc.normalized;
    for (size_t i = 0; i < acc.count; ++i)
      for (int c = 0; c < comps; ++c)
        (*out)[i * comps + c] = ComponentValue(base + i * stride + c * comp_size, acc.componentType, norm);
  }
  if (acc.sparse.isSparse) {
    const auto& sp = acc.sparse;
    if (sp.count < 0 || static_cast<size_t>(sp.count) > acc.count)
      return Error(what + ": sparse count " + std::to_string(sp.count) + " exceeds the accessor count");
    const int index_size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(sp.indices.componentType));
    if (index_size <= 0 || sp.indices.byteOffset < 0 || sp.values.byteOffset < 0)
      return Error(what + ": invalid sparse indices");
    auto idx_view = read_view(sp.indices.bufferView, sp.indices.byteOffset, sp.count, index_size, what + " sparse");
    if (!idx_view.ok()) return idx_view.status();
    auto val_view = read_view(sp.values.bufferView, sp.values.byteOffset, sp.count, elem_size, what + " sparse");
    if (!val_view.ok()) return val_view.status();
    for (int k = 0; k < sp.count; ++k) {
      const double target = ComponentValue(idx_view->first + k * index_size, sp.indices.componentType, false);
      if (target < 0 || target >= static_cast<double>(acc.count))
        return Error(what + ": sparse index " + std::to_string(static_cast<int64_t>(target)) + " out of range");
      const size_t t = static_cast<size_t>(target);
      for (int c = 0; c < comps; ++c)
        (*out)[t * comps + c] = ComponentValue(val_view->first + k * elem_size + c * comp_size,
                                               acc.componentType, normalise && acc.normalized);
    }
  }
  return Status::Ok();
}

Eigen::Matrix4d LocalTransform(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[c * 4 + r];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1],
                                                                node.translation[2]));
  if (node.rotation.size() == 4) {
    Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    if (q.norm() > 1e-12) t.rotate(q.normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

Status GltfReader::VisitNode(int node, const Eigen::Matrix4d& parent, int depth, std::vector<char>* on_path) {
  if (node < 0 || node >= static_cast<int>(model_.nodes.size()))
    return Error("node " + std::to_string(node) + " does not exist");
  if ((*on_path)[node]) return Error("the node hierarchy has a cycle through node " + std::to_string(node));
  if (depth > kMaxNodeDepth) return Error("the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth));
  if (++instances_ > kMaxInstances) return Error("the scene instantiates too many nodes");
  const tinygltf::Node& n = model_.nodes[node];
  const Eigen::Matrix4d world = parent * LocalTransform(n);
  if (!world.allFinite()) return Error("node " + std::to_string(node) + " has a non-finite transform");
  if (n.mesh >= 0) {
    if (Status s = AddMesh(n.mesh, world, n.name); !s.ok()) return s;
  }
  (*on_path)[node] = 1;
  for (int child : n.children) {
    if (Status s = VisitNode(child, world, depth + 1, on_path); !s.ok()) return s;
  }
  (*on_path)[node] = 0;
  return Status::Ok();
}

Status GltfReader::AddMesh(int mesh_index, const Eigen::Matrix4d& world, const std::string& node_name) {
  if (mesh_index >= static_cast<int>(model_.meshes.size()))
    return Error("a node refers to mesh " + std::to_string(mesh_index) + ", which does not exist");
  const tinygltf::Mesh& mesh = model_.meshes[mesh_index];
  const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
  const Eigen::Vector3d offset = world.topRightCorner<3, 1>();
  const double det = linear.determinant();
  const Eigen::Matrix3d normal_matrix = std::abs(det) > 1e-300 ? Eigen::Matrix3d(linear.inverse().transpose())
                                                               : Eigen::Matrix3d::Identity();
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const tinygltf::Primitive& prim = mesh.primitives[p];
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    const bool triangles = mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
                           mode == TINYGLTF_MODE_TRIANGLE_FAN;
    if (!triangles && !(allow_points_ && mode == TINYGLTF_MODE_POINTS)) { ++skipped_primitives_; continue; }
    const auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) return Error("mesh " + std::to_string(mesh_index) + " has no POSITION");
    std::vector<double> values;
    int comps = 0;
    size_t count = 0;
    if (Status s = ReadAccessor(pos_it->second, false, &values, &comps, &count); !s.ok()) return s;
    if (comps != 3) return Error("POSITION accessor is not VEC3");
    MeshPart part;
    TriangleMesh& m = part.mesh;
    m.positions.resize(count);
    for (size_t i = 0; i < count; ++i) {
      const Eigen::Vector3d v(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
      if (!v.allFinite()) return Error("vertex " + std::to_string(i) + " of mesh " + std::to_string(mesh_index) +
                                       " has a non-finite coordinate");
      m.positions[i] = (linear * v + offset).cast<float>();
    }
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
      size_t n = 0;
      if (Status s = ReadAccessor(it->second, true, &values, &comps, &n); !s.ok()) return s;
      if (comps == 3 && n == count) {
        m.normals.resize(count);
        for (size_t i = 0; i < count; ++i) {
          Eigen::Vector3d nv = normal_matrix * Eigen::Vector3d(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
          const double len = nv.norm();
          m.normals[i] = (len > 1e-12 && std::isfinite(len) ? Eigen::Vector3d(nv / len) : Eigen::Vector3d::Zero())
                             .cast<float>();
        }
      }
    }
    if (auto it = prim.attributes.find("COLOR_0"); it != prim.attributes.end()) {
      size_t n = 0;
      if (Status s = ReadAccessor(it->second, true, &values, &comps, &n); !s.ok()) return s;
      if ((comps == 3 || comps == 4) && n == count) {
        m.colors.resize(count);
        for (size_t i = 0; i < count; ++i)
          for (int c = 0; c < 3; ++c)
            m.colors[i][c] = static_cast<float>(std::isfinite(values[i * comps + c])
                                                    ? std::clamp(values[i * comps + c], 0.0, 1.0) : 0.0);
      }
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      size_t n = 0;
      if (Status s = ReadAccessor(it->second, true, &values, &comps, &n); !s.ok()) return s;
      if (comps == 2 && n == count) {
        m.uvs.resize(count);
        for (size_t i = 0; i < count; ++i)
          m.uvs[i] = Eigen::Vector2f(static_cast<float>(values[2 * i]), static_cast<float>(values[2 * i + 1]));
      }
    }
    std::vector<uint32_t> indices;
    if (prim.indices >= 0) {
      size_t n = 0;
      if (Status s = ReadAccessor(prim.indices, false, &values, &comps, &n); !s.ok()) return s;
      const int type = model_.accessors[prim.indices].componentType;
      if (comps != 1 || (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                         type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
        return Error("index accessor " + std::to_string(prim.indices) + " is not an unsigned integer scalar");
      indices.resize(n);
      for (size_t i = 0; i < n; ++i) {
        if (values[i] >= static_cast<double>(count))
          return Error("index " + std::to_string(static_cast<uint64_t>(values[i])) + " in mesh " +
                       std::to_string(mesh_index) + " is out of range (" + std::to_string(count) + " vertices)");
        indices[i] = static_cast<uint32_t>(values[i]);
      }
    } else {
      indices.resize(count);
      for (size_t i = 0; i < count; ++i) indices[i] = static_cast<uint32_t>(i);
    }
    const bool flip = det < 0;  // a mirroring transform turns counter-clockwise faces clockwise
    auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (flip) m.faces.push_back({a, c, b});
      else m.faces.push_back({a, b, c});
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      for (size_t i = 0; i + 2 < indices.size(); i += 3) add(indices[i], indices[i + 1], indices[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < indices.size(); ++i) {
        if (i % 2 == 0) add(indices[i], indices[i + 1], indices[i + 2]);
        else add(indices[i + 1], indices[i], indices[i + 2]);
      }
    } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
      for (size_t i = 1; i + 1 < indices.size(); ++i) add(indices[0], indices[i], indices[i + 1]);
    }
    if (prim.material >= 0) {
      if (prim.material >= static_cast<int>(model_.materials.size()))
        return Error("a primitive refers to material " + std::to_string(prim.material) + ", which does not exist");
      const auto& factor = model_.materials[prim.material].pbrMetallicRoughness.baseColorFactor;
      if (factor.size() >= 3) {
        part.has_color = true;
        for (int c = 0; c < 3; ++c)
          part.color[c] = static_cast<float>(std::isfinite(factor[c]) ? std::clamp(factor[c], 0.0, 1.0) : 0.8);
      }
    }
    part.name = !mesh.name.empty() ? mesh.name : !node_name.empty() ? node_name : "mesh" + std::to_string(mesh_index);
    if (mesh.primitives.size() > 1) part.name += "_" + std::to_string(p);
    if (m.faces.empty() && !allow_points_) { ++skipped_primitives_; continue; }
    parts_.push_back(std::move(part));
  }
  return Status::Ok();
}

StatusOr<std::vector<MeshPart>> GltfReader::Read() {
  std::vector<int> roots;
  if (!model_.scenes.empty()) {
    const int scene = model_.defaultScene >= 0 && model_.defaultScene < static_cast<int>(model_.scenes.size())
                          ? model_.defaultScene : 0;
    roots = model_.scenes[scene].nodes;
  } else {
    // No scene: every node that is nobody's child is a root.
    std::vector<char> is_child(model_.nodes.size(), 0);
    for (const auto& n : model_.nodes)
      for (int c : n.children)
        if (c >= 0 && c < static_cast<int>(is_child.size())) is_child[c] = 1;
    for (size_t i = 0; i < model_.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(static_cast<int>(i));
  }
  std::vector<char> on_path(model_.nodes.size(), 0);
  for (int root : roots) {
    if (Status s = VisitNode(root, Eigen::Matrix4d::Identity(), 0, &on_path); !s.ok()) return s;
  }
  if (parts_.empty()) {
    std::string why = model_.meshes.empty() ? "the file has no meshes"
                      : roots.empty()       ? "the scene has no nodes"
                                            : "the scene has no triangle primitives";
    if (skipped_primitives_ > 0) why += " (" + std::to_string(skipped_primitives_) + " point/line primitives skipped)";
    return Error(why);
  }
  if (skipped_primitives_ > 0)
    Log().debug("{}: skipped {} non-triangle primitives", file_, skipped_primitives_);
  return std::move(parts_);
}

// tinygltf's file reader, refusing any file outside the glTF's own folder (user_data: that folder, absolute and
// normalised): a URI like "../../secret.bin", an absolute path or a file found in the working directory.
bool ReadInsideFolder(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user_data) {
  const auto& folder = *static_cast<const std::filesystem::path*>(user_data);
  const std::filesystem::path file = std::filesystem::absolute(path).lexically_normal();
  const std::filesystem::path relative = file.lexically_relative(folder);
  if (relative.empty() || *relative.begin() == "..") {
    if (err) *err = "refused: the file lies outside the glTF's folder " + folder.string();
    return false;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    if (err) *err = "not a regular file";
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, path, nullptr);
}

}  // namespace

StatusOr<std::vector<MeshPart>> ReadGltfParts(const std::string& path, bool allow_points) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(IgnoreImage, nullptr);
  std::filesystem::path folder = std::filesystem::absolute(path).lexically_normal().parent_path();
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&tinygltf::FileExists, &tinygltf::ExpandFilePath, &ReadInsideFolder,
                                              &tinygltf::WriteWholeFile, &folder});
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = LowerExtension(path) == ".glb";
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  } catch (const std::bad_alloc&) {
    return Status::Error("cannot read glTF: the parser ran out of memory (corrupt sizes or URIs?)").WithContext(path);
  } catch (const std::exception& e) {
    return Status::Error(std::string("cannot read glTF: ") + e.what()).WithContext(path);
  }
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return Status::Error("cannot read glTF: " + (err.empty() ? std::string("unknown error") : err)).WithContext(path);
  }
  if (!warn.empty()) Log().debug("{}: tinygltf: {}", path, warn);
  GltfReader reader(model, path, allow_points);
  return reader.Read();
}

}  // namespace twinlabel::internal
