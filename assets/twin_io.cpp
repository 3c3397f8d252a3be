// LoadTwin dispatch (twin.json, folder, single mesh), units check, and SaveTwin (PLY files + twin.json).
#include "assets/twin_io.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>

#include "assets/mesh_io.h"
#include "assets/mesh_readers.h"
#include "assets/twin_internal.h"
#include "core/log.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The twin description inside a folder: twin.json, else the only *.twin.json; empty when none.
StatusOr<std::string> FindDescription(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "twin.json", ec)) return (dir / "twin.json").string();
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.is_regular_file(ec) && EndsWith(Lower(entry.path().filename().string()), ".twin.json"))
      found.push_back(entry.path().string());
  if (found.size() > 1)
    return Status::Error("the folder holds several *.twin.json files; open one of them").WithContext(dir.string());
  return found.empty() ? std::string() : found.front();
}

std::string SafeFileStem(const std::string& name, size_t index) {
  std::string out;
  for (char c : name) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    out += keep ? c : '_';
  }
  while (!out.empty() && out.front() == '.') out.erase(out.begin());
  if (out.empty()) out = "structure" + std::to_string(index);
  return out;
}

}  // namespace

StatusOr<PatientTwin> LoadTwin(const std::string& path, const TwinLoadOptions& options, TwinLoadReport* report) {
  if (!options.Check()) return Status::Error("invalid twin load options");
  TwinLoadReport local;
  TwinLoadReport& rep = report != nullptr ? *report : local;
  rep = TwinLoadReport();
  std::error_code ec;
  if (!fs::exists(path, ec)) return Status::Error("no such file or folder").WithContext(path);
  StatusOr<PatientTwin> twin = Status::Error("unreadable twin");
  std::string description;
  if (fs::is_directory(path, ec)) {
    StatusOr<std::string> found = FindDescription(path);
    if (!found.ok()) return found.status();
    description = *found;
    if (description.empty()) {
      rep.source_kind = "folder";
      twin = internal::ReadTwinFolder(path, &rep);
    }
  } else if (internal::LowerExtension(path) == ".json") {
    description = path;
  } else {
    rep.source_kind = "mesh";
    twin = internal::ReadTwinMeshFile(path);
  }
  if (!description.empty()) {
    rep.source_kind = "twin.json";
    rep.description_path = description;
    twin = internal::ReadTwinJson(description, options, &rep);
  }
  if (!twin.ok()) return twin.status();
  if (Status s = twin->Validate(); !s.ok()) return s.WithContext(path);

  rep.units = CheckUnits(twin->Bounds(), options.units);
  if (!rep.units.plausible_mm) {
    std::string warning = "units: " + rep.units.message;
    if (options.apply_units_suggestion && rep.units.suggested_scale != 1.0) {
      for (TwinStructure& s : twin->structures) s.mesh.Scale(rep.units.suggested_scale);
      if (twin->prototype_from_twin) twin->prototype_from_twin->translation *= rep.units.suggested_scale;
      rep.units_applied = true;
      warning += " (applied)";
    }
    rep.warnings.push_back(warning);
  }
  for (const std::string& w : rep.warnings) Log().warn("{}: {}", path, w);
  return twin;
}

StatusOr<PatientTwin> LoadTwin(const std::string& path) { return LoadTwin(path, TwinLoadOptions()); }

StatusOr<std::string> SaveTwin(const std::string& dir, const PatientTwin& twin) {
  if (Status s = twin.Validate(); !s.ok()) return s.WithContext("cannot save the twin");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) return Status::Error("cannot create the folder: " + ec.message()).WithContext(dir);
  PatientTwin saved = twin;
  std::set<std::string> used;
  for (size_t i = 0; i < saved.structures.size(); ++i) {
    TwinStructure& s = saved.structures[i];
    const std::string stem = SafeFileStem(s.name, i);
    std::string file = stem + ".ply";
    for (int k = 2; used.count(Lower(file)) > 0; ++k) file = stem + "_" + std::to_string(k) + ".ply";
    used.insert(Lower(file));
    s.file = file;
    if (Status st = SavePly((fs::path(dir) / file).string(), s.mesh, true); !st.ok()) return st;
  }
  const std::string json_path = (fs::path(dir) / "twin.json").string();
  std::ofstream out(json_path, std::ios::trunc);
  if (!out) return Status::Error("cannot create the file").WithContext(json_path);
  out << internal::TwinToJson(saved).dump(2) << "\n";
  out.close();
  if (!out) return Status::Error("writing failed").WithContext(json_path);
  return json_path;
}

}  // namespace twinlabel
