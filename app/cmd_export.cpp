#include <memory>

#include "app/command.h"
#include "app/progress.h"
#include "labelling/dataset_export.h"
#include "labelling/project_types.h"

namespace twinlabel::app {
namespace {

struct ExportArgs {
  std::string project, format = "regression", out, sequence, phases, image_format = "jpg";
  int size = 224, threads = 2, quality = 95;
  int64_t stride = 1, first = 0, last = -1;
  bool include_flagged = false, include_interpolated = false, per_structure = false, recentre = false, json = false;
  double min_confidence = ExportFilter().min_confidence;
};

int RunExport(const ExportArgs& a) {
  DatasetExportOptions options;
  const auto format = ExportFormatFromName(a.format);
  if (!format) return Fail("--format must be regression, bop or csv");
  options.format = *format;
  options.out_dir = a.out;
  options.sequence = a.sequence;
  options.size = a.size;
  options.threads = a.threads;
  options.jpeg_quality = a.quality;
  options.image_ext = "." + a.image_format;
  options.bop_per_structure = a.per_structure;
  options.bop_recentre = a.recentre;
  options.filter.stride = a.stride;
  options.filter.first = a.first;
  if (a.last >= 0) options.filter.last = a.last;
  options.filter.include_flagged = a.include_flagged;
  options.filter.include_interpolated = a.include_interpolated;
  options.filter.min_confidence = a.min_confidence;
  if (!a.phases.empty()) {
    std::stringstream ss(a.phases);
    for (std::string p; std::getline(ss, p, ',');) {
      auto phase = SurgicalPhaseFromName(p);
      if (!phase) return Fail("unknown surgical phase '" + p + "'");
      options.filter.phases.push_back(*phase);
    }
  }
  auto store = ProjectStore::Open(a.project, OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  Job job("export");
  StatusOr<DatasetExportResult> result = Status::Error("export did not run");
  {
    ProgressPrinter progress(job, "export " + a.format);
    result = ExportDataset(**store, options, job);
  }
  if (!result.ok()) return Fail(result.status());
  for (const ExportExclusions& e : result->exclusions)
    if (!e.content_checked)
      std::cerr << "twinlabel: warning: sequence '" << e.sequence
                << "' was never content-checked (black, blank, blurred or smoky frames are not known); run "
                   "`twinlabel check` first\n";
  const nlohmann::json excluded = ExclusionsJson(result->exclusions, options.filter);
  nlohmann::json doc = {{"format", a.format},
                        {"out", a.out},
                        {"sequences", result->sequences},
                        {"frames_written", result->frames_written},
                        {"frames_verified_existing", result->frames_verified_existing},
                        {"frames_excluded_flagged", result->frames_excluded_flagged},
                        {"frames_excluded_review", result->frames_excluded_review},
                        {"frames_excluded", excluded["frames_excluded"]},
                        {"excluded_by_reason", excluded["counts"]},
                        {"excluded_file", result->exclusions_path},
                        {"manifest", result->manifest_path},
                        {"seconds", result->seconds}};
  if (a.json) {
    doc["excluded"] = excluded;  // rules, counts and every excluded range per sequence
    PrintJson(doc);
  } else {
    PrintHuman(doc);
  }
  return kExitOk;
}

}  // namespace

void SetupExport(CLI::App& command, Runner& run) {
  auto a = std::make_shared<ExportArgs>();
  command.add_option("PROJECT", a->project, "project file (.twinlabel)")->required();
  command.add_option("--format", a->format, "regression | bop | csv")->capture_default_str();
  command.add_option("--out", a->out, "output folder")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: all)");
  command.add_option("--size", a->size, "regression image size S (S x S)")->capture_default_str();
  command.add_option("--stride", a->stride, "keep every N-th frame")->capture_default_str();
  command.add_option("--from", a->first, "first frame");
  command.add_option("--to", a->last, "last frame (inclusive)");
  command.add_option("--phases", a->phases, "comma-separated surgical phases to keep");
  command.add_option("--image-format", a->image_format, "jpg | png (regression)")->capture_default_str();
  command.add_option("--quality", a->quality, "JPEG quality")->capture_default_str();
  command.add_option("--threads", a->threads, "encoding threads")->capture_default_str();
  command.add_flag("--include-flagged", a->include_flagged,
                   "keep frames under open anomaly flags (frame-content ones included: black, blank, blur, smoke ...)");
  command.add_flag("--include-interpolated", a->include_interpolated,
                   "keep interpolated poses (left out by default: no image evidence supports them)");
  command.add_option("--min-confidence", a->min_confidence,
                     "leave out tracked poses whose confidence is under C (0 keeps all; keyframes are never judged)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command.add_flag("--per-structure", a->per_structure, "BOP: one object per structure");
  command.add_flag("--recentre", a->recentre,
                   "BOP: centre each model at its bounding-box centre (BOP's convention); poses and manifest.json follow");
  command.add_flag("--json", a->json, "print the summary as JSON");
  run = [a] { return RunExport(*a); };
}

}  // namespace twinlabel::app
