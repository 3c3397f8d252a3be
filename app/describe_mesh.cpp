#include "app/describe.h"

#include "assets/twin_io.h"

namespace twinlabel::app {
namespace {

nlohmann::json BoxJson(const BoundingBox& box) {
  if (box.Empty()) return nullptr;
  return {{"min", {box.min.x(), box.min.y(), box.min.z()}},
          {"max", {box.max.x(), box.max.y(), box.max.z()}},
          {"size", {box.Size().x(), box.Size().y(), box.Size().z()}}};
}

}  // namespace

StatusOr<nlohmann::json> DescribeMeshOrTwin(const std::string& path) {
  TwinLoadReport report;
  StatusOr<PatientTwin> twin = LoadTwin(path, TwinLoadOptions(), &report);
  if (!twin.ok()) return twin.status();
  nlohmann::json doc;
  doc["kind"] = report.source_kind == "mesh" ? "mesh" : "twin";
  doc["source"] = report.source_kind;
  if (!report.description_path.empty()) doc["description"] = report.description_path;
  doc["name"] = twin->name;
  nlohmann::json structures = nlohmann::json::array();
  bool all_watertight = true;
  double volume = 0.0;
  for (const TwinStructure& s : twin->structures) {
    const bool watertight = s.mesh.IsWatertight();
    all_watertight = all_watertight && watertight;
    const double v = s.mesh.SignedVolume();
    volume += v;
    structures.push_back({{"name", s.name},
                          {"role", RoleName(s.role)},
                          {"file", s.file},
                          {"vertices", s.mesh.NumVertices()},
                          {"faces", s.mesh.NumFaces()},
                          {"bbox_mm", BoxJson(s.mesh.Bounds())},
                          {"watertight", watertight},
                          {"volume_mm3", v},
                          {"surface_area_mm2", s.mesh.SurfaceArea()},
                          {"color", {s.color.x(), s.color.y(), s.color.z()}},
                          {"opacity", s.opacity},
                          {"visible", s.visible}});
  }
  doc["structures"] = structures;
  doc["vertices"] = twin->NumVertices();
  doc["faces"] = twin->NumFaces();
  const BoundingBox box = twin->Bounds();
  doc["bbox_mm"] = BoxJson(box);
  doc["diagonal_mm"] = box.Diagonal();
  // The volume is exact only for closed meshes; "watertight" says whether every structure is closed.
  doc["watertight"] = all_watertight;
  doc["volume_mm3"] = volume;
  doc["units_hint"] = {{"plausible_mm", report.units.plausible_mm},
                       {"suggested_unit", report.units.suggested_unit},
                       {"suggested_scale", report.units.suggested_scale},
                       {"message", report.units.message}};
  if (twin->prototype_from_twin) {
    const Eigen::Vector3d& t = twin->prototype_from_twin->translation;
    doc["prototype_from_twin"] = {{"R", twin->prototype_from_twin->RotationRowMajor()}, {"t", {t.x(), t.y(), t.z()}}};
  }
  doc["warnings"] = report.warnings;
  return doc;
}

}  // namespace twinlabel::app
