#include "tracking/pose_errors.h"

#include <algorithm>
#include <cmath>

namespace twinlabel {
namespace {

const TriangleMesh* ReferenceMesh(const PatientTwin& twin) {
  if (twin.structures.empty()) return nullptr;
  const int idx = twin.FindRole(StructureRole::kParenchyma);
  return &twin.structures.at(idx >= 0 ? static_cast<size_t>(idx) : 0).mesh;
}

}  // namespace

PoseErrorReference MakePoseErrorReference(const PatientTwin& twin) {
  PoseErrorReference ref;
  if (const TriangleMesh* mesh = ReferenceMesh(twin)) {
    ref.vertices.reserve(mesh->positions.size());
    for (const auto& p : mesh->positions) ref.vertices.push_back(p.cast<double>());
    ref.centroid = twin.Centroid();
  }
  return ref;
}

PoseError ComparePoses(const PoseErrorReference& reference, const Rigid3& predicted, const Rigid3& label) {
  PoseError e;
  e.translation_mm = (predicted * reference.centroid - label * reference.centroid).norm();
  e.rotation_deg = RotationDistance(predicted, label) * 180.0 / M_PI;
  e.origin_translation_mm = TranslationDistance(predicted, label);
  double sum = 0;
  for (const Eigen::Vector3d& v : reference.vertices) sum += (predicted * v - label * v).norm();
  e.vertex_mm = reference.vertices.empty() ? 0.0 : sum / static_cast<double>(reference.vertices.size());
  return e;
}

PoseError ComparePoses(const PatientTwin& twin, const Rigid3& predicted, const Rigid3& label) {
  return ComparePoses(MakePoseErrorReference(twin), predicted, label);
}

double MeanVertexDistanceMm(const PatientTwin& twin, const Rigid3& a, const Rigid3& b, size_t step) {
  const TriangleMesh* mesh = ReferenceMesh(twin);
  if (mesh == nullptr) return 0.0;
  step = std::max<size_t>(step, 1);
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < mesh->positions.size(); i += step, ++n) {
    const Eigen::Vector3d p = mesh->positions[i].cast<double>();
    sum += (a * p - b * p).norm();
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace twinlabel
