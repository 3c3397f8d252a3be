#pragma once
// A JSON description of a project for `twinlabel info PROJECT --json` and the GUI's project panel.
#include <nlohmann/json.hpp>

#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

// {"kind": "project", "schema_version", "author", "created_at", "read_only", "twins": [...],
//  "sequences": [{id, name, video, calibration, twin_id, patient_id, side, fps, frame_count, width, height,
//  "keyframes", "keyframe_frames": [...], "tracked_frames", "poses_by_source": {name: count}, "anomalies",
//  "open_anomalies"}], "totals": {"sequences", "keyframes", "tracked_frames", "anomalies", "open_anomalies"}}.
StatusOr<nlohmann::json> DescribeProjectJson(const ProjectStore& store);

}  // namespace twinlabel
