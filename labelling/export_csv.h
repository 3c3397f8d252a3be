#pragma once
// Per-frame poses with provenance and quality as CSV (poses.csv), plus one pose-track JSON per sequence.
#include "labelling/dataset_export.h"

namespace twinlabel {

StatusOr<DatasetExportResult> ExportCsv(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const DatasetExportOptions& options, Job& job);

}  // namespace twinlabel
