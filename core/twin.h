#pragma once
// The patient twin: named anatomical structures segmented from CT, all in one twin frame (mm).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"

namespace twinlabel {

enum class StructureRole { kParenchyma, kTumour, kArtery, kVein, kUrinaryTract, kOther };

// "parenchyma", "tumour", "artery", "vein", "urinary_tract", "other".
const char* RoleName(StructureRole role);
// Parses a role name (also accepts "tumor", "kidney", "ureter" and similar); unknown names give kOther.
StructureRole RoleFromName(const std::string& name);

struct TwinStructure {
  std::string name;
  StructureRole role = StructureRole::kOther;
  std::string file;  // source file, relative to the twin description when loaded from one
  TriangleMesh mesh;
  Eigen::Vector3f color = Eigen::Vector3f(0.8f, 0.3f, 0.3f);  // RGB 0-1
  float opacity = 1.0f;
  bool visible = true;
};

struct PatientTwin {
  std::string name;
  std::vector<TwinStructure> structures;
  // The rigid part of the registration of this twin to the shape prototype, when known.
  std::optional<Rigid3> prototype_from_twin;

  BoundingBox Bounds() const;
  size_t NumVertices() const;
  size_t NumFaces() const;
  // Index of the first structure with a role, or -1.
  int FindRole(StructureRole role) const;
  // Index of the structure with a name, or -1.
  int FindName(const std::string& name) const;
  // Centroid of the parenchyma when present, else of all structures together (mm, twin frame).
  Eigen::Vector3d Centroid() const;
  Status Validate() const;
};

}  // namespace twinlabel
