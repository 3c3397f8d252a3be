#pragma once
// BOP scenewise export: one scene per sequence under train/, undistorted RGB (BOP has no distortion), masks,
// scene_camera/scene_gt/scene_gt_info, models/ PLY (mm, normals) with models_info.json, camera.json and manifest.json
// (objects with their twin, structures and model_from_twin; scenes with their sequence and obj_ids). Every twin
// brings its own objects (one merged, or one per structure). No depth exists, so px_count_valid is the silhouette's
// pixel count inside the image; px_count_all counts the whole silhouette, also outside it (bop_gt_info.h).
#include "labelling/dataset_export.h"

namespace twinlabel {

StatusOr<DatasetExportResult> ExportBop(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const DatasetExportOptions& options, Job& job);

}  // namespace twinlabel
