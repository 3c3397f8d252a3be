// The *.twin.json twin description (shared/CLI.md): structures with files relative to the json, colours 0-1.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "assets/mesh_io.h"
#include "assets/twin_internal.h"

namespace twinlabel::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Unit names accepted in "units" and their scale to mm.
bool UnitScale(const std::string& unit, double* scale) {
  if (unit == "mm") *scale = 1.0;
  else if (unit == "cm") *scale = 10.0;
  else if (unit == "m") *scale = 1000.0;
  else if (unit == "um") *scale = 0.001;
  else return false;
  return true;
}

// A structure file must stay inside the twin's folder unless the caller allows otherwise.
Status CheckRelative(const std::string& file, bool allow_outside) {
  const fs::path p(file);
  if (file.empty()) return Status::Error("a structure has an empty \"file\"");
  if (allow_outside) return Status::Ok();
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory())
    return Status::Error("structure file '" + file +
                         "' is an absolute path; use a path relative to the twin.json, or, for a twin.json of your own, pass "
                         "--allow-outside-paths to `twinlabel new`");
  for (const fs::path& part : p)
    if (part == "..")
      return Status::Error("structure file '" + file +
                           "' climbs out of the twin's folder with '..'; move it beside the twin.json, or, for a "
                           "twin.json of your own, pass --allow-outside-paths to `twinlabel new`");
  return Status::Ok();
}

StatusOr<Eigen::Vector3f> ReadColor(const json& value, const std::string& where) {
  if (!value.is_array() || value.size() != 3)
    return Status::Error(where + ": \"color\" must be an array of 3 numbers in 0-1");
  Eigen::Vector3f c;
  for (int k = 0; k < 3; ++k) {
    if (!value[k].is_number()) return Status::Error(where + ": \"color\" must hold numbers");
    const double v = value[k].get<double>();
    if (!(v >= 0.0 && v <= 1.0))
      return Status::Error(where + ": \"color\" component " + std::to_string(v) + " is outside 0-1");
    c[k] = static_cast<float>(v);
  }
  return c;
}

StatusOr<Rigid3> ReadPose(const json& value) {
  if (!value.is_object() || !value.contains("R") || !value.contains("t"))
    return Status::Error("\"prototype_from_twin\" must be {\"R\": [9 numbers, row-major], \"t\": [3 numbers, mm]}");
  const json& r = value["R"];
  const json& t = value["t"];
  if (!r.is_array() || r.size() != 9 || !t.is_array() || t.size() != 3)
    return Status::Error("\"prototype_from_twin\": R needs 9 numbers and t needs 3");
  std::array<double, 9> rm;
  Eigen::Vector3d tv;
  for (int k = 0; k < 9; ++k) {
    if (!r[k].is_number()) return Status::Error("\"prototype_from_twin\": R holds a non-number");
    rm[k] = r[k].get<double>();
  }
  for (int k = 0; k < 3; ++k) {
    if (!t[k].is_number()) return Status::Error("\"prototype_from_twin\": t holds a non-number");
    tv[k] = t[k].get<double>();
  }
  Eigen::Matrix3d m;
  for (int k = 0; k < 9; ++k) m(k / 3, k % 3) = rm[k];
  if (!m.allFinite() || !tv.allFinite() || (m.transpose() * m - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
      m.determinant() < 0)
    return Status::Error("\"prototype_from_twin\": R is not a rotation matrix");
  return Rigid3::FromRowMajor(rm, tv);
}

}  // namespace

StatusOr<PatientTwin> ReadTwinJson(const std::string& path, const TwinLoadOptions& options, TwinLoadReport* report) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open the twin description").WithContext(path);
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    return Status::Error(std::string("not valid JSON: ") + e.what()).WithContext(path);
  }
  auto fail = [&](const std::string& message) { return Status::Error(message).WithContext(path); };
  if (!doc.is_object()) return fail("a twin description must be a JSON object");
  if (!doc.contains("structures") || !doc["structures"].is_array() || doc["structures"].empty())
    return fail("\"structures\" must be a non-empty array");
  double scale = 1.0;
  if (doc.contains("units")) {
    if (!doc["units"].is_string() || !UnitScale(doc["units"].get<std::string>(), &scale))
      return fail("\"units\" must be one of \"mm\", \"cm\", \"m\", \"um\"");
  }
  PatientTwin twin;
  twin.name = doc.value("name", fs::path(path).stem().stem().string());
  if (doc.contains("prototype_from_twin") && !doc["prototype_from_twin"].is_null()) {
    StatusOr<Rigid3> pose = ReadPose(doc["prototype_from_twin"]);
    if (!pose.ok()) return pose.status().WithContext(path);
    // The pose is in mm; a file in other units has its translation scaled with the coordinates.
    Rigid3 p = *pose;
    p.translation *= scale;
    twin.prototype_from_twin = p;
  }
  const fs::path base = fs::path(path).parent_path();
  std::set<std::string> names;
  for (size_t i = 0; i < doc["structures"].size(); ++i) {
    const json& js = doc["structures"][i];
    const std::string where = "structure " + std::to_string(i);
    if (!js.is_object()) return fail(where + " is not an object");
    if (!js.contains("file") || !js["file"].is_string()) return fail(where + " has no \"file\" string");
    TwinStructure s;
    s.file = js["file"].get<std::string>();
    if (Status st = CheckRelative(s.file, options.allow_outside_paths); !st.ok()) return st.WithContext(path);
    s.name = js.contains("name") && js["name"].is_string() ? js["name"].get<std::string>()
                                                           : fs::path(s.file).stem().string();
    if (s.name.empty()) s.name = fs::path(s.file).stem().string();
    if (!names.insert(s.name).second) return fail("two structures are named '" + s.name + "'");
    if (js.contains("role")) {
      if (!js["role"].is_string()) return fail(where + ": \"role\" must be a string");
      s.role = RoleFromName(js["role"].get<std::string>());
    } else {
      s.role = RoleFromName(s.name);
    }
    s.color = DefaultRoleColor(s.role);
    if (js.contains("color")) {
      StatusOr<Eigen::Vector3f> c = ReadColor(js["color"], where + " (" + s.name + ")");
      if (!c.ok()) return c.status().WithContext(path);
      s.color = *c;
    }
    if (js.contains("opacity")) {
      if (!js["opacity"].is_number()) return fail(where + ": \"opacity\" must be a number in 0-1");
      const double o = js["opacity"].get<double>();
      if (!(o >= 0.0 && o <= 1.0)) return fail(where + ": \"opacity\" must be in 0-1");
      s.opacity = static_cast<float>(o);
    }
    if (js.contains("visible")) {
      if (!js["visible"].is_boolean()) return fail(where + ": \"visible\" must be true or false");
      s.visible = js["visible"].get<bool>();
    }
    const fs::path file = fs::path(s.file).is_absolute() ? fs::path(s.file) : base / s.file;
    StatusOr<TriangleMesh> mesh = LoadMesh(file.string());
    if (!mesh.ok()) return mesh.status().WithContext(path + ", structure '" + s.name + "'");
    s.mesh = std::move(mesh).value();
    if (scale != 1.0) s.mesh.Scale(scale);
    twin.structures.push_back(std::move(s));
  }
  if (report != nullptr && scale != 1.0)
    report->warnings.push_back("twin.json gives units \"" + doc["units"].get<std::string>() +
                               "\"; coordinates scaled by " + nlohmann::json(scale).dump() + " to mm");
  return twin;
}

json TwinToJson(const PatientTwin& twin) {
  json doc;
  doc["name"] = twin.name;
  doc["units"] = "mm";
  json structures = json::array();
  for (const TwinStructure& s : twin.structures) {
    structures.push_back({{"name", s.name},
                          {"role", RoleName(s.role)},
                          {"file", s.file},
                          {"color", {s.color.x(), s.color.y(), s.color.z()}},
                          {"opacity", s.opacity},
                          {"visible", s.visible}});
  }
  doc["structures"] = structures;
  if (twin.prototype_from_twin) {
    const std::array<double, 9> r = twin.prototype_from_twin->RotationRowMajor();
    const Eigen::Vector3d& t = twin.prototype_from_twin->translation;
    doc["prototype_from_twin"] = {{"R", r}, {"t", {t.x(), t.y(), t.z()}}};
  }
  return doc;
}

}  // namespace twinlabel::internal
