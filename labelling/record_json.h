#pragma once
// JSON forms of store records, used in audit rows, `twinlabel info --json` and pose export. Poses appear as
// {"R": [9 row-major], "t": [3] mm} (cam_from_twin); unknown quality figures are left out.
#include <nlohmann/json.hpp>

#include "labelling/project_types.h"

namespace twinlabel {

nlohmann::json PoseToJson(const Rigid3& pose);
nlohmann::json QualityToJson(const PoseQuality& quality);
nlohmann::json KeyframeToJson(const KeyframeRecord& keyframe);
nlohmann::json FramePoseToJson(const FramePose& pose);
nlohmann::json SequenceToJson(const SequenceRecord& sequence);
nlohmann::json TwinToJson(const TwinRecord& twin);
nlohmann::json AnomalyToJson(const AnomalyRecord& anomaly);

}  // namespace twinlabel
