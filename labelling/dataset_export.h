#pragma once
// Dataset export of a labelled project: the pose-regression format of the kidney study (standardised images and
// cam_from_prototype labels), the BOP scenewise layout, and CSV/pose-track JSON. Deterministic (same project ->
// same bytes) and resumable (finished files are verified and skipped on a re-run).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/job.h"
#include "labelling/export_selection.h"
#include "labelling/project_store.h"
#include "labelling/sequence_context.h"

namespace twinlabel {

enum class ExportFormat { kRegression, kBop, kCsv };
std::optional<ExportFormat> ExportFormatFromName(const std::string& name);

struct DatasetExportOptions {
  ExportFormat format = ExportFormat::kRegression;
  std::string out_dir;
  std::string sequence;          // name or id; empty = every sequence
  ExportFilter filter;
  int size = 224;                // regression: output images are size x size
  // regression: the intrinsics of the output images; unset = the project setting "export.K_default", else derived
  // from the first sequence. Set it to give exports of several projects one K_default (`twinlabel train`).
  std::optional<Eigen::Matrix3d> K_default;
  std::string image_ext = ".jpg";  // regression: ".jpg" or ".png"
  int jpeg_quality = 95;
  int threads = 2;               // encoding threads
  bool bop_per_structure = false;  // BOP: one obj_id per structure instead of one merged object (per twin)
  bool bop_recentre = false;       // BOP: models centred at their bounding-box centre; poses become
                                   // cam_from_twin * T(centre), the shift is written to manifest.json
  bool Check() const;
};

struct DatasetExportResult {
  int64_t frames_written = 0;
  int64_t frames_verified_existing = 0;  // already present and valid from an earlier run
  int64_t frames_excluded_flagged = 0;
  int64_t frames_excluded_review = 0;
  int64_t sequences = 0;
  std::string manifest_path;
  // What every sequence's selection left out and why (ExportSelection::exclusions), written to `exclusions_path`
  // (excluded.json in the output folder, every format; the regression manifest holds it too).
  std::vector<ExportExclusions> exclusions;
  std::string exclusions_path;
  double seconds = 0;
};

// Every sequence's context (video opened) and selected frames, loaded before writing so progress has a total;
// the excluded-frame counts are added to `result`. Shared by the exporters.
struct ExportInputs {
  std::vector<SequenceContext> contexts;
  std::vector<ExportSelection> selections;
  int64_t total_frames = 0;
};
StatusOr<ExportInputs> LoadExportInputs(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const ExportFilter& filter, DatasetExportResult* result);

// Runs the export; progress and cancel through `job` (frames done / total).
StatusOr<DatasetExportResult> ExportDataset(const ProjectStore& store, const DatasetExportOptions& options, Job& job);

}  // namespace twinlabel
