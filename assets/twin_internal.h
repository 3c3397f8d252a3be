#pragma once
// Twin readers and writers behind LoadTwin / SaveTwin (assets-internal).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "assets/twin_io.h"

namespace twinlabel::internal {

// Reads a *.twin.json; structure files relative to its folder.
StatusOr<PatientTwin> ReadTwinJson(const std::string& path, const TwinLoadOptions& options, TwinLoadReport* report);
// The twin.json document for `twin`, with each structure's `file` as given in the structures.
nlohmann::json TwinToJson(const PatientTwin& twin);
// Reads every mesh file in a folder as one structure each, with scikit-surgery colours.txt and
// patient_defaults.json applied when present.
StatusOr<PatientTwin> ReadTwinFolder(const std::string& dir, TwinLoadReport* report);
// The same for a list of files (mesh files, colours.txt, patient_defaults.json; others are skipped with a warning
// when they look like meshes); each structure's `file` is the path as given.
StatusOr<PatientTwin> ReadTwinFiles(const std::vector<std::string>& files, const std::string& twin_name,
                                    TwinLoadReport* report);
// One mesh file as a one-structure twin.
StatusOr<PatientTwin> ReadTwinMeshFile(const std::string& path);
// A display colour for a structure role (RGB 0-1).
Eigen::Vector3f DefaultRoleColor(StructureRole role);
// True for the extensions LoadMesh understands.
bool IsMeshExtension(const std::string& lower_ext);

}  // namespace twinlabel::internal
