#pragma once
// Resuming an export safely: a finished image is reused only when it was made the same way. What image bytes depend
// on (format, output size, K_default, each image folder's sequence and camera) is kept in export_state.json in the
// output folder and compared on every run, so a changed K_default, camera or image size is refused, never mixed.
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/camera_model.h"
#include "core/status.h"

namespace twinlabel {

struct ExportSignature {
  nlohmann::json global = nlohmann::json::object();  // settings of the whole export (format, size, K_default ...)
  std::map<std::string, nlohmann::json> folders;      // image folder relative to the output -> what its images use
};

// {"K": 9 numbers row-major, "dist": [...], "width", "height"} of a camera, for a signature.
nlohmann::json CameraSignature(const CameraModel& camera);

// Compares `signature` with export_state.json in `out_dir`: a different global setting while a recorded folder
// holds files, or a folder holding files recorded with another sequence or camera, is refused with a message naming
// what changed; an image folder that holds files but has no record (an older export) is refused too. Otherwise
// writes the merged record (folders of earlier runs are kept) before any image is written.
[[nodiscard]] Status CheckAndRecordExportSignature(const std::string& out_dir, const ExportSignature& signature);

}  // namespace twinlabel
