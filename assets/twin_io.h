#pragma once
// Patient twins on disk: a *.twin.json description (see shared/CLI.md), a folder of meshes (one structure per
// file, named after it), or a single mesh file; scikit-surgery colours.txt / patient_defaults.json on import.
#include <string>
#include <vector>

#include "assets/mesh_units.h"
#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

struct TwinLoadOptions {
  // Accept structure files in a twin.json given as absolute paths or climbing out with "..".
  bool allow_outside_paths = false;
  // Multiply all coordinates by the units suggestion when the twin's size looks like metres or centimetres.
  bool apply_units_suggestion = false;
  UnitsCheckOptions units;
  bool Check() const { return units.Check(); }
};

// What LoadTwin found beside the twin itself.
struct TwinLoadReport {
  std::string source_kind;  // "twin.json", "folder" or "mesh"
  std::string description_path;  // the *.twin.json read, when there was one
  UnitsCheck units;         // on the whole twin's bounding box (after any json "units")
  bool units_applied = false;
  std::vector<std::string> warnings;  // also logged
};

// Loads a twin from a *.twin.json, a folder (its twin.json when present, else every mesh file in it) or one mesh
// file. Coordinates end up in mm; the units warning, when any, is logged and recorded in `report`.
StatusOr<PatientTwin> LoadTwin(const std::string& path, const TwinLoadOptions& options,
                               TwinLoadReport* report = nullptr);
StatusOr<PatientTwin> LoadTwin(const std::string& path);
// The role a structure's name suggests, for meshes without a description: RoleFromName, except that a name with
// a word naming a part of the organ ("liver_cysts", "kidney_stones", "bile_duct") is "other", not "parenchyma".
StructureRole GuessStructureRole(const std::string& name);

// Writes every structure as binary PLY into `dir` and a `twin.json` beside them; returns the json path.
StatusOr<std::string> SaveTwin(const std::string& dir, const PatientTwin& twin);

}  // namespace twinlabel
