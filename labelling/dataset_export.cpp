#include "labelling/dataset_export.h"

#include <chrono>
#include <filesystem>

#include "labelling/export_bop.h"
#include "labelling/export_csv.h"
#include "labelling/export_regression.h"
#include "labelling/export_util.h"

namespace twinlabel {

std::optional<ExportFormat> ExportFormatFromName(const std::string& name) {
  if (name == "regression") return ExportFormat::kRegression;
  if (name == "bop") return ExportFormat::kBop;
  if (name == "csv") return ExportFormat::kCsv;
  return std::nullopt;
}

bool DatasetExportOptions::Check() const {
  return !out_dir.empty() && filter.Check() && size >= 16 && size <= 4096 && (image_ext == ".jpg" || image_ext == ".png") &&
         jpeg_quality >= 1 && jpeg_quality <= 100 && threads >= 1;
}

StatusOr<ExportInputs> LoadExportInputs(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const ExportFilter& filter, DatasetExportResult* result) {
  ExportInputs in;
  for (const SequenceRecord& seq : sequences) {
    auto ctx = LoadSequenceContext(store, seq, true);
    if (!ctx.ok()) return ctx.status().WithContext("sequence " + seq.name);
    auto sel = SelectExportFrames(store, seq, filter);
    if (!sel.ok()) return sel.status();
    in.total_frames += static_cast<int64_t>(sel->frames.size());
    result->frames_excluded_flagged += sel->excluded_flagged;
    result->frames_excluded_review += sel->excluded_review;
    result->exclusions.push_back(sel->exclusions);
    in.contexts.push_back(std::move(*ctx));
    in.selections.push_back(std::move(*sel));
  }
  return in;
}

StatusOr<DatasetExportResult> ExportDataset(const ProjectStore& store, const DatasetExportOptions& options, Job& job) {
  if (!options.Check())
    return Status::Error("export options: need --out, size 16-4096, .jpg or .png, quality 1-100, threads >= 1");
  auto selected = store.SelectSequences(options.sequence);
  if (!selected.ok()) return selected.status();
  std::vector<SequenceRecord> sequences = std::move(*selected);
  if (sequences.empty()) return Status::Error("the project has no sequences to export");
  const auto start = std::chrono::steady_clock::now();
  StatusOr<DatasetExportResult> result = Status::Error("unknown export format");
  switch (options.format) {
    case ExportFormat::kRegression: result = ExportRegression(store, sequences, options, job); break;
    case ExportFormat::kBop: result = ExportBop(store, sequences, options, job); break;
    case ExportFormat::kCsv: result = ExportCsv(store, sequences, options, job); break;
  }
  if (!result.ok()) return result;
  result->sequences = static_cast<int64_t>(sequences.size());
  const nlohmann::json excluded = ExclusionsJson(result->exclusions, options.filter);
  result->exclusions_path = (std::filesystem::path(options.out_dir) / "excluded.json").string();
  if (Status s = export_util::MakeDirs(options.out_dir); !s.ok()) return s;
  if (Status s = export_util::WriteTextAtomic(result->exclusions_path, excluded.dump(1) + "\n"); !s.ok()) return s;
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (result->frames_written + result->frames_verified_existing == 0) {
    std::string why;
    for (const auto& [reason, n] : excluded["counts"].items())
      why += (why.empty() ? "" : ", ") + std::to_string(n.get<int64_t>()) + " " + reason;
    return Status::Error("nothing to export: no frame has a pose the image supports (left out: " +
                         (why.empty() ? std::string("none") : why) + "; see " + result->exclusions_path +
                         "; --include-flagged, --include-interpolated and --min-confidence 0 opt back in)");
  }
  return result;
}

}  // namespace twinlabel
