// Mesh formats read through assimp (STL, OBJ, PLY, FBX, DAE, 3MF, OFF, ...), node transforms applied.
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "assets/mesh_readers.h"
#include "core/log.h"

namespace twinlabel::internal {
namespace {

constexpr int kMaxNodeDepth = 128;
constexpr size_t kMaxInstances = 100000;

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return e;
}

// Every array a post-processing step will walk exists and every face index is in range.
Status CheckRawScene(const aiScene& scene) {
  if (scene.mNumMeshes > 0 && scene.mMeshes == nullptr) return Status::Error("the scene lists meshes it does not hold");
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh* mesh = scene.mMeshes[m];
    if (mesh == nullptr) return Status::Error("mesh " + std::to_string(m) + " is missing");
    if (mesh->mNumVertices > kMaxMeshElements || mesh->mNumFaces > kMaxMeshElements)
      return Status::Error("mesh " + std::to_string(m) + " is too large");
    if (mesh->mNumVertices > 0 && mesh->mVertices == nullptr)
      return Status::Error("mesh " + std::to_string(m) + " has no vertex positions");
    if (mesh->mNumFaces > 0 && mesh->mFaces == nullptr)
      return Status::Error("mesh " + std::to_string(m) + " has a face count but no faces");
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices > 0 && face.mIndices == nullptr)
        return Status::Error("face " + std::to_string(f) + " has no indices");
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          return Status::Error("face " + std::to_string(f) + " refers to vertex " + std::to_string(face.mIndices[k]) +
                               " but the mesh has " + std::to_string(mesh->mNumVertices));
    }
  }
  return Status::Ok();
}

class AssimpReader {
 public:
  AssimpReader(const aiScene& scene, std::string file, bool allow_points)
      : scene_(scene), file_(std::move(file)), allow_points_(allow_points) {}

  StatusOr<std::vector<MeshPart>> Read() {
    if (scene_.mRootNode == nullptr) return Error("the file has no scene");
    if (Status s = Visit(*scene_.mRootNode, Eigen::Matrix4d::Identity(), 0); !s.ok()) return s;
    if (parts_.empty()) {
      if (scene_.mNumMeshes == 0) return Error("the file has no meshes");
      return Error(skipped_point_meshes_ > 0 ? "the file has points or lines but no triangles (a point cloud? "
                                               "load it as one)"
                                             : "the file has no triangles");
    }
    return std::move(parts_);
  }

 private:
  Status Error(const std::string& message) const { return Status::Error(message).WithContext(file_); }

  Status Visit(const aiNode& node, const Eigen::Matrix4d& parent, int depth) {
    if (depth > kMaxNodeDepth) return Error("the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth));
    if (++instances_ > kMaxInstances) return Error("the scene instantiates too many nodes");
    const Eigen::Matrix4d world = parent * ToEigen(node.mTransformation);
    if (!world.allFinite()) return Error(std::string("node '") + node.mName.C_Str() + "' has a non-finite transform");
    for (unsigned i = 0; i < node.mNumMeshes; ++i) {
      const unsigned index = node.mMeshes[i];
      if (index >= scene_.mNumMeshes || scene_.mMeshes[index] == nullptr)
        return Error("a node refers to mesh " + std::to_string(index) + ", which does not exist");
      if (Status s = AddMesh(*scene_.mMeshes[index], world, node.mName.C_Str()); !s.ok()) return s;
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) {
      if (node.mChildren[c] == nullptr) continue;
      if (Status s = Visit(*node.mChildren[c], world, depth + 1); !s.ok()) return s;
    }
    return Status::Ok();
  }

  Status AddMesh(const aiMesh& mesh, const Eigen::Matrix4d& world, const std::string& node_name) {
    if (mesh.mNumVertices > kMaxMeshElements || mesh.mNumFaces > kMaxMeshElements)
      return Error("mesh is too large");
    if (mesh.mNumVertices == 0) return Status::Ok();  // an empty sub-mesh (e.g. an empty STL solid)
    if (mesh.mVertices == nullptr) return Error("mesh has no vertex positions");
    if (mesh.mNumFaces > 0 && mesh.mFaces == nullptr) return Error("mesh has a face count but no faces");
    const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
    const Eigen::Vector3d offset = world.topRightCorner<3, 1>();
    const double det = linear.determinant();
    const Eigen::Matrix3d normal_matrix = std::abs(det) > 1e-300 ? Eigen::Matrix3d(linear.inverse().transpose())
                                                                 : Eigen::Matrix3d::Identity();
    MeshPart part;
    TriangleMesh& m = part.mesh;
    m.positions.resize(mesh.mNumVertices);
    for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
      const aiVector3D& v = mesh.mVertices[i];
      const Eigen::Vector3d p(v.x, v.y, v.z);
      if (!p.allFinite()) return Error("vertex " + std::to_string(i) + " has a non-finite coordinate");
      m.positions[i] = (linear * p + offset).cast<float>();
    }
    if (mesh.mNormals != nullptr) {
      m.normals.resize(mesh.mNumVertices);
      for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
        const aiVector3D& n = mesh.mNormals[i];
        Eigen::Vector3d nv = normal_matrix * Eigen::Vector3d(n.x, n.y, n.z);
        const double len = nv.norm();
        m.normals[i] = (len > 1e-12 && std::isfinite(len) ? Eigen::Vector3d(nv / len) : Eigen::Vector3d::Zero())
                           .cast<float>();
      }
    }
    if (mesh.mColors[0] != nullptr) {
      m.colors.resize(mesh.mNumVertices);
      for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
        const aiColor4D& c = mesh.mColors[0][i];
        const float rgb[3] = {c.r, c.g, c.b};
        for (int k = 0; k < 3; ++k) m.colors[i][k] = std::isfinite(rgb[k]) ? std::clamp(rgb[k], 0.0f, 1.0f) : 0.0f;
      }
    }
    if (mesh.mTextureCoords[0] != nullptr) {
      m.uvs.resize(mesh.mNumVertices);
      for (unsigned i = 0; i < mesh.mNumVertices; ++i)
        m.uvs[i] = Eigen::Vector2f(mesh.mTextureCoords[0][i].x, mesh.mTextureCoords[0][i].y);
    }
    const bool flip = det < 0;
    size_t non_triangles = 0;
    m.faces.reserve(mesh.mNumFaces);
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3 || face.mIndices == nullptr) { ++non_triangles; continue; }
      std::array<uint32_t, 3> tri = {face.mIndices[0], face.mIndices[1], face.mIndices[2]};
      for (uint32_t index : tri)
        if (index >= mesh.mNumVertices)
          return Error("face " + std::to_string(f) + " refers to vertex " + std::to_string(index) + " of " +
                       std::to_string(mesh.mNumVertices));
      if (flip) std::swap(tri[1], tri[2]);
      m.faces.push_back(tri);
    }
    if (m.faces.empty()) {
      ++skipped_point_meshes_;
      if (!allow_points_) return Status::Ok();
    }
    if (mesh.mMaterialIndex < scene_.mNumMaterials && scene_.mMaterials[mesh.mMaterialIndex] != nullptr) {
      const aiMaterial& material = *scene_.mMaterials[mesh.mMaterialIndex];
      aiString name;
      aiColor4D diffuse;
      const bool named_default = material.Get(AI_MATKEY_NAME, name) == AI_SUCCESS &&
                                 std::string(name.C_Str()) == AI_DEFAULT_MATERIAL_NAME;
      if (!named_default && material.Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS &&
          std::isfinite(diffuse.r) && std::isfinite(diffuse.g) && std::isfinite(diffuse.b)) {
        part.has_color = true;
        part.color = Eigen::Vector3f(std::clamp(diffuse.r, 0.0f, 1.0f), std::clamp(diffuse.g, 0.0f, 1.0f),
                                     std::clamp(diffuse.b, 0.0f, 1.0f));
      }
    }
    part.name = mesh.mName.length > 0 ? std::string(mesh.mName.C_Str()) : node_name;
    if (part.name.empty()) part.name = "part" + std::to_string(parts_.size());
    if (non_triangles > 0) Log().debug("{}: skipped {} point/line faces in '{}'", file_, non_triangles, part.name);
    parts_.push_back(std::move(part));
    return Status::Ok();
  }

  const aiScene& scene_;
  std::string file_;
  bool allow_points_;
  std::vector<MeshPart> parts_;
  size_t instances_ = 0;
  size_t skipped_point_meshes_ = 0;
};

}  // namespace

StatusOr<std::vector<MeshPart>> ReadAssimpParts(const std::string& path, bool allow_points) {
  Assimp::Importer importer;
  // No aiProcess_ValidateDataStructure: it rejects point clouds and empty sub-meshes; AddMesh checks every
  // count and index itself.
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices;
  if (LowerExtension(path) == ".stl") {
    // STL stores one normal per face; dropping it lets shared corners weld into one vertex.
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS);
    flags |= aiProcess_RemoveComponent;
  }
  const aiScene* scene = nullptr;
  try {
    // Parse without post-processing first: the post-processing steps trust the indices and crash on bad ones.
    scene = importer.ReadFile(path, 0);
    if (scene != nullptr) {
      if (Status s = CheckRawScene(*scene); !s.ok()) return s.WithContext(path);
      scene = importer.ApplyPostProcessing(flags);
    }
  } catch (const std::exception& e) {
    return Status::Error(std::string("cannot read mesh: ") + e.what()).WithContext(path);
  }
  if (scene == nullptr) {
    std::string err = importer.GetErrorString();
    if (err.empty()) err = "unknown error";
    return Status::Error("cannot read mesh: " + err).WithContext(path);
  }
  AssimpReader reader(*scene, path, allow_points);
  return reader.Read();
}

}  // namespace twinlabel::internal
