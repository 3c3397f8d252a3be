#include "core/twin.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>

namespace twinlabel {
namespace {

// Lower case, with spaces, dashes and dots turned into underscores.
std::string NormaliseName(const std::string& name) {
  std::string out;
  out.reserve(name.size());
  for (char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) {
      out.push_back(static_cast<char>(std::tolower(u)));
    } else if (!out.empty() && out.back() != '_') {
      out.push_back('_');
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

bool ContainsAny(const std::string& text, std::initializer_list<const char*> needles) {
  for (const char* n : needles)
    if (text.find(n) != std::string::npos) return true;
  return false;
}

}  // namespace

const char* RoleName(StructureRole role) {
  switch (role) {
    case StructureRole::kParenchyma: return "parenchyma";
    case StructureRole::kTumour: return "tumour";
    case StructureRole::kArtery: return "artery";
    case StructureRole::kVein: return "vein";
    case StructureRole::kUrinaryTract: return "urinary_tract";
    case StructureRole::kOther: return "other";
  }
  return "other";
}

StructureRole RoleFromName(const std::string& name) {
  const std::string n = NormaliseName(name);
  if (n.empty()) return StructureRole::kOther;
  // Specific structures first: "renal artery" is an artery, not parenchyma.
  if (ContainsAny(n, {"tumour", "tumor", "lesion", "lump", "cancer", "carcinoma", "neoplasm"}))
    return StructureRole::kTumour;
  if (ContainsAny(n, {"arter", "aorta"})) return StructureRole::kArtery;
  if (ContainsAny(n, {"vein", "vena", "venous", "cava", "portal"})) return StructureRole::kVein;
  if (ContainsAny(n, {"urinary", "ureter", "urether", "collecting", "calyx", "calyce", "pelvis"}))
    return StructureRole::kUrinaryTract;
  if (ContainsAny(n, {"parenchyma", "kidney", "renal", "cortex", "liver", "organ"})) return StructureRole::kParenchyma;
  return StructureRole::kOther;
}

BoundingBox PatientTwin::Bounds() const {
  BoundingBox box;
  for (const auto& s : structures) {
    const BoundingBox b = s.mesh.Bounds();
    if (!b.Empty()) {
      box.Extend(b.min);
      box.Extend(b.max);
    }
  }
  return box;
}

size_t PatientTwin::NumVertices() const {
  size_t n = 0;
  for (const auto& s : structures) n += s.mesh.NumVertices();
  return n;
}

size_t PatientTwin::NumFaces() const {
  size_t n = 0;
  for (const auto& s : structures) n += s.mesh.NumFaces();
  return n;
}

int PatientTwin::FindRole(StructureRole role) const {
  for (size_t i = 0; i < structures.size(); ++i)
    if (structures[i].role == role) return static_cast<int>(i);
  return -1;
}

int PatientTwin::FindName(const std::string& name) const {
  for (size_t i = 0; i < structures.size(); ++i)
    if (structures[i].name == name) return static_cast<int>(i);
  return -1;
}

Eigen::Vector3d PatientTwin::Centroid() const {
  const int parenchyma = FindRole(StructureRole::kParenchyma);
  if (parenchyma >= 0 && !structures[parenchyma].mesh.positions.empty())
    return structures[parenchyma].mesh.Centroid();
  TriangleMesh all;
  for (const auto& s : structures) {
    TriangleMesh geometry;
    geometry.positions = s.mesh.positions;
    geometry.faces = s.mesh.faces;
    all.Append(geometry);
  }
  return all.Centroid();
}

Status PatientTwin::Validate() const {
  if (structures.empty()) return Status::Error("twin '" + name + "' has no structures");
  if (structures.size() > static_cast<size_t>(std::numeric_limits<int16_t>::max()))
    return Status::Error("twin '" + name + "' has " + std::to_string(structures.size()) +
                         " structures; at most 32767 are supported");
  for (size_t i = 0; i < structures.size(); ++i) {
    const TwinStructure& s = structures[i];
    const std::string where = "structure " + std::to_string(i) + " '" + s.name + "'";
    if (Status st = s.mesh.Validate(true); !st.ok()) return st.WithContext(where);
    if (!s.color.allFinite() || (s.color.array() < 0).any() || (s.color.array() > 1).any())
      return Status::Error(where + ": colour must have RGB components in [0, 1]");
    if (!(s.opacity >= 0 && s.opacity <= 1)) return Status::Error(where + ": opacity must be in [0, 1]");
  }
  if (prototype_from_twin && !prototype_from_twin->IsValid())
    return Status::Error("twin '" + name + "': prototype_from_twin is not a valid rigid transform");
  return Status::Ok();
}

}  // namespace twinlabel
