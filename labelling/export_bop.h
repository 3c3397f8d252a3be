#pragma once
// BOP scenewise export: one scene per sequence under train/, undistorted RGB (BOP has no distortion), masks,
// scene_camera/scene_gt/scene_gt_info, models/ PLY (mm, normals) with models_info.json, and camera.json.
// No depth exists, so px_count_valid equals px_count_all (every silhouette pixel inside the image counts as valid).
#include "labelling/dataset_export.h"

namespace twinlabel {

StatusOr<DatasetExportResult> ExportBop(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const DatasetExportOptions& options, Job& job);

}  // namespace twinlabel
