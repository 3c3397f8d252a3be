// Twins from a folder of meshes or one mesh file, with scikit-surgery colours.txt / patient_defaults.json.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "assets/mesh_io.h"
#include "assets/mesh_readers.h"
#include "assets/twin_internal.h"

namespace twinlabel::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A name key that lets "liver_tumours" match "liver_tumor" and "hepatic_veins" match "hepatic_vein".
std::string MatchKey(const std::string& name) {
  std::string k = Lower(name);
  for (char& c : k)
    if (c == ' ' || c == '-') c = '_';
  for (size_t pos; (pos = k.find("tumour")) != std::string::npos;) k.replace(pos, 6, "tumor");
  while (!k.empty() && k.back() == 's') k.pop_back();
  return k;
}

struct StyleOverride {
  bool has_color = false;
  Eigen::Vector3f color;
  bool has_opacity = false;
  float opacity = 1.0f;
  bool has_visible = false;
  bool visible = true;
};

// colours.txt: "file.vtk, r, g, b" per line, 0-1 (0-255 accepted when any component exceeds 1).
Status ReadColoursTxt(const fs::path& path, std::map<std::string, Eigen::Vector3f>* by_key) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open").WithContext(path.string());
  std::string line;
  size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) {
      const size_t a = f.find_first_not_of(" \t");
      const size_t b = f.find_last_not_of(" \t");
      fields.push_back(a == std::string::npos ? "" : f.substr(a, b - a + 1));
    }
    if (fields.size() < 4)
      return Status::Error("line " + std::to_string(number) + ": expected 'file, r, g, b'").WithContext(path.string());
    Eigen::Vector3f c;
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      c[k] = std::strtof(fields[1 + k].c_str(), &end);
      if (end == fields[1 + k].c_str() || !std::isfinite(c[k]) || c[k] < 0)
        return Status::Error("line " + std::to_string(number) + ": '" + fields[1 + k] + "' is not a colour value")
            .WithContext(path.string());
    }
    if (c.maxCoeff() > 1.0f) c /= 255.0f;
    (*by_key)[MatchKey(fs::path(fields[0]).stem().string())] = c.cwiseMin(1.0f);
  }
  return Status::Ok();
}

// patient_defaults.json: {"structure": {"colour": [0-255 x3], "opacity": 0-1, "visibility": bool}, ...}.
Status ReadPatientDefaults(const fs::path& path, std::map<std::string, StyleOverride>* by_key) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open").WithContext(path.string());
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    return Status::Error(std::string("not valid JSON: ") + e.what()).WithContext(path.string());
  }
  if (!doc.is_object()) return Status::Error("expected an object of structures").WithContext(path.string());
  for (const auto& [name, entry] : doc.items()) {
    if (!entry.is_object()) continue;
    StyleOverride style;
    if (entry.contains("colour") && entry["colour"].is_array() && entry["colour"].size() == 3) {
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        if (!entry["colour"][k].is_number()) { ok = false; break; }
        style.color[k] = entry["colour"][k].get<float>();
      }
      if (ok && style.color.allFinite() && style.color.minCoeff() >= 0) {
        if (style.color.maxCoeff() > 1.0f) style.color /= 255.0f;
        style.color = style.color.cwiseMin(1.0f);
        style.has_color = true;
      }
    }
    if (entry.contains("opacity") && entry["opacity"].is_number()) {
      style.has_opacity = true;
      style.opacity = std::clamp(entry["opacity"].get<float>(), 0.0f, 1.0f);
    }
    if (entry.contains("visibility") && entry["visibility"].is_boolean()) {
      style.has_visible = true;
      style.visible = entry["visibility"].get<bool>();
    }
    (*by_key)[MatchKey(name)] = style;
  }
  return Status::Ok();
}

StatusOr<TwinStructure> StructureFromFile(const fs::path& file) {
  StatusOr<std::vector<MeshPart>> parts = LoadMeshParts(file.string());
  if (!parts.ok()) return parts.status();
  TwinStructure s;
  s.name = file.stem().string();
  s.file = file.filename().string();
  s.role = GuessStructureRole(s.name);
  s.color = DefaultRoleColor(s.role);
  if (parts->size() == 1 && parts->front().has_color) s.color = parts->front().color;
  if (parts->size() == 1) {
    s.mesh = std::move(parts->front().mesh);
  } else {
    // Parts with their own material colours keep them as vertex colours.
    bool coloured = false;
    for (const MeshPart& p : *parts) coloured = coloured || p.has_color;
    for (MeshPart& p : *parts) {
      if (coloured && p.mesh.colors.empty()) p.mesh.colors.assign(p.mesh.positions.size(), p.color);
      s.mesh.Append(p.mesh);
    }
  }
  return s;
}

// Name words that make an organ-named structure a part of the organ rather than its parenchyma ("liver_cysts").
bool IsPartWord(std::string token) {
  static const char* const kWords[] = {"cyst", "stone", "calculu", "duct", "bile", "biliary", "gallbladder", "gall",
                                       "ligament", "drain", "fat", "capsule", "hilum", "fissure", "nodule"};
  while (token.size() > 3 && token.back() == 's') token.pop_back();
  for (const char* w : kWords)
    if (token == w) return true;
  return false;
}

}  // namespace

}  // namespace twinlabel::internal

namespace twinlabel {

StructureRole GuessStructureRole(const std::string& name) {
  const StructureRole role = RoleFromName(name);
  if (role != StructureRole::kParenchyma) return role;
  // RoleFromName sees "liver" in "liver_cysts": not the parenchyma when a word names a part of the organ.
  std::string token;
  for (char c : name + "_") {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) {
      token.push_back(static_cast<char>(std::tolower(u)));
      continue;
    }
    if (internal::IsPartWord(token)) return StructureRole::kOther;
    token.clear();
  }
  return role;
}

}  // namespace twinlabel

namespace twinlabel::internal {

Eigen::Vector3f DefaultRoleColor(StructureRole role) {
  switch (role) {
    case StructureRole::kParenchyma: return {0.80f, 0.45f, 0.35f};
    case StructureRole::kTumour: return {0.95f, 0.85f, 0.20f};
    case StructureRole::kArtery: return {0.85f, 0.10f, 0.10f};
    case StructureRole::kVein: return {0.20f, 0.30f, 0.85f};
    case StructureRole::kUrinaryTract: return {0.95f, 0.95f, 0.55f};
    case StructureRole::kOther: break;
  }
  return {0.70f, 0.70f, 0.70f};
}

bool IsMeshExtension(const std::string& ext) {
  for (const char* e : {".stl", ".obj", ".ply", ".vtk", ".gltf", ".glb", ".off", ".fbx", ".dae", ".3mf"})
    if (ext == e) return true;
  return false;
}

StatusOr<PatientTwin> ReadTwinMeshFile(const std::string& path) {
  StatusOr<TwinStructure> s = StructureFromFile(path);
  if (!s.ok()) return s.status();
  PatientTwin twin;
  twin.name = fs::path(path).stem().string();
  twin.structures.push_back(std::move(s).value());
  return twin;
}

StatusOr<PatientTwin> ReadTwinFolder(const std::string& dir, TwinLoadReport* report) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file(ec)) files.push_back(entry.path().string());
  }
  if (ec) return Status::Error("cannot list the folder: " + ec.message()).WithContext(dir);
  std::sort(files.begin(), files.end());
  std::string name = fs::path(dir).filename().string();
  if (name.empty()) name = fs::path(dir).parent_path().filename().string();
  StatusOr<PatientTwin> twin = ReadTwinFiles(files, name, report);
  if (!twin.ok()) return twin.status().WithContext(dir);
  for (TwinStructure& s : twin->structures) s.file = fs::path(s.file).filename().string();
  return twin;
}

StatusOr<PatientTwin> ReadTwinFiles(const std::vector<std::string>& paths, const std::string& twin_name,
                                    TwinLoadReport* report) {
  std::vector<std::string> warnings;
  std::map<std::string, Eigen::Vector3f> colours;
  std::map<std::string, StyleOverride> defaults;
  PatientTwin twin;
  twin.name = twin_name;
  for (const std::string& path : paths) {
    const fs::path file(path);
    const std::string name = Lower(file.filename().string());
    const std::string ext = LowerExtension(file.string());
    if (name == "colours.txt" || name == "colors.txt") {
      if (Status s = ReadColoursTxt(file, &colours); !s.ok()) return s;
    } else if (name == "patient_defaults.json") {
      if (Status s = ReadPatientDefaults(file, &defaults); !s.ok()) return s;
    } else if (IsMeshExtension(ext)) {
      StatusOr<TwinStructure> s = StructureFromFile(file);
      if (!s.ok()) return s.status();
      s->file = path;
      if (twin.FindName(s->name) >= 0) {
        const std::string base = s->name;
        int k = 2;
        while (twin.FindName(base + "_" + std::to_string(k)) >= 0) ++k;
        s->name = base + "_" + std::to_string(k);
        warnings.push_back("two meshes are named '" + base + "'; " + file.filename().string() + " is called '" +
                           s->name + "'");
      }
      twin.structures.push_back(std::move(s).value());
    } else if (ext == ".vtp" || ext == ".vtu" || ext == ".xyz") {
      warnings.push_back("skipped " + file.filename().string() + " (not a supported surface mesh format)");
    }
  }
  if (twin.structures.empty())
    return Status::Error("no mesh files (.stl .obj .ply .vtk .gltf .glb ...) among the inputs");
  for (TwinStructure& s : twin.structures) {
    std::string key = MatchKey(s.name);
    if (defaults.count(key) == 0) key = MatchKey(fs::path(s.file).stem().string());  // "liver_2" from liver.vtk
    if (auto it = defaults.find(key); it != defaults.end()) {
      if (it->second.has_color) s.color = it->second.color;
      if (it->second.has_opacity) s.opacity = it->second.opacity;
      if (it->second.has_visible) s.visible = it->second.visible;
    }
    // colours.txt names the files themselves, so it wins over the generic defaults.
    if (auto it = colours.find(MatchKey(fs::path(s.file).stem().string())); it != colours.end()) s.color = it->second;
  }
  if (report != nullptr)
    report->warnings.insert(report->warnings.end(), warnings.begin(), warnings.end());
  return twin;
}

}  // namespace twinlabel::internal
