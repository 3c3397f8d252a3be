#pragma once
// The pose-regression dataset of the kidney study: each frame undistorted and warped to K_default (S x S), with
// labels cam_from_prototype (= cam_from_twin * twin_from_prototype) and cam_from_twin, a manifest (CSV + JSON),
// leave-one-patient-out folds and the prototype mesh for a mesh loss.
#include "labelling/dataset_export.h"

namespace twinlabel {

StatusOr<DatasetExportResult> ExportRegression(const ProjectStore& store,
                                               const std::vector<SequenceRecord>& sequences,
                                               const DatasetExportOptions& options, Job& job);

}  // namespace twinlabel
