#pragma once
// Patient twins on disk: a *.twin.json description (see shared/CLI.md), a folder of meshes (one structure per
// file, named after it), or a single mesh file; scikit-surgery colours.txt / patient_defaults.json on import.
#include <string>

#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

StatusOr<PatientTwin> LoadTwin(const std::string& path);
// Writes every structure as binary PLY into `dir` and a `twin.json` beside them; returns the json path.
StatusOr<std::string> SaveTwin(const std::string& dir, const PatientTwin& twin);

}  // namespace twinlabel
