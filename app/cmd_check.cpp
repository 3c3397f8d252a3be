#include <iostream>
#include <map>
#include <memory>

#include "app/command.h"
#include "app/progress.h"
#include "labelling/anomaly_check.h"

namespace twinlabel::app {
namespace {

struct CheckArgs {
  std::string project, sequence;
  bool json = false;
  bool no_video = false;
};

int RunCheck(const CheckArgs& a) {
  auto store = ProjectStore::Open(a.project);
  if (!store.ok()) return Fail(store.status());
  if ((*store)->read_only()) return Fail("cannot store flags: " + (*store)->read_only_reason());
  std::vector<SequenceRecord> sequences;
  if (a.sequence.empty()) {
    auto all = (*store)->ListSequences();
    if (!all.ok()) return Fail(all.status());
    sequences = *all;
  } else {
    auto one = (*store)->FindSequence(a.sequence);
    if (!one.ok()) return Fail(one.status());
    sequences.push_back(*one);
  }
  if (sequences.empty()) return Fail("the project has no sequences");
  nlohmann::json flags = nlohmann::json::array();
  nlohmann::json summary = nlohmann::json::object();
  std::vector<std::string> reviewed_lines;
  for (const SequenceRecord& seq : sequences) {
    Job job("check");
    FrameEvidenceOptions evidence;
    evidence.measure_content = !a.no_video;
    evidence.job = &job;
    StatusOr<AnomalyCheckResult> result = Status::Error("check did not run");
    {
      ProgressPrinter progress(job, "check " + seq.name + (a.no_video ? "" : ": frame content"));
      result = RunAnomalyCheck(**store, seq, evidence);
    }
    if (!result.ok()) return Fail(result.status().WithContext("sequence " + seq.name));
    std::map<std::string, int> counts;
    auto add = [&](const AnomalyRecord& r, bool reopened) {
      nlohmann::json f = {{"sequence", seq.name}, {"id", r.id},           {"type", r.type},
                          {"first", r.first},     {"last", r.last},       {"severity", r.severity},
                          {"value", r.value},     {"review", ReviewStateName(r.review)}};
      if (reopened) {
        f["reopened"] = true;
        f["note"] = r.note;
      }
      flags.push_back(f);
      ++counts[r.type];
    };
    for (const AnomalyRecord& r : result->reopened) add(r, true);
    for (const AnomalyRecord& r : result->open) add(r, false);
    summary[seq.name] = {{"frames_checked", result->frames_checked},
                         {"open_flags", result->open.size() + result->reopened.size()},
                         {"new_open_flags", result->open.size()},
                         {"reviewed_kept", result->reviewed_kept},
                         {"reviewed_reopened", result->reopened.size()},
                         {"reviewed_not_detected", result->reviewed_not_detected},
                         {"by_type", counts}};
    reviewed_lines.push_back("sequence " + seq.name + ": reviewed flags " + std::to_string(result->reviewed_kept) +
                             " kept, " + std::to_string(result->reopened.size()) + " re-opened (poses changed), " +
                             std::to_string(result->reviewed_not_detected) + " no longer detected (kept)");
    if (result->evidence.content_measured)
      summary[seq.name]["frame_content"] = {{"frames", result->evidence.content_frames},
                                            {"seconds", result->evidence.content_seconds},
                                            {"frames_per_second", result->evidence.content_frames_per_second}};
    else
      summary[seq.name]["frame_content"] = {{"skipped", true},
                                            {"flags_kept_from_earlier_check", result->evidence.content_flags_kept}};
  }
  if (a.json) {
    // The document stays the list of open flags; the review counts go to stderr (and are in the text output).
    for (const std::string& line : reviewed_lines) std::cerr << "twinlabel check: " << line << "\n";
    PrintJson(flags);
  } else {
    PrintHuman(summary);
    for (const auto& f : flags) {
      std::cout << "  " << f["sequence"].get<std::string>() << "  #" << f["id"] << "  " << f["type"].get<std::string>()
                << "  frames " << f["first"] << "-" << f["last"] << "  severity " << f["severity"].get<double>()
                << "  value " << f["value"].get<double>();
      if (f.contains("reopened")) std::cout << "  " << f["note"].get<std::string>();
      std::cout << "\n";
    }
  }
  return kExitOk;
}

}  // namespace

void SetupCheck(CLI::App& command, Runner& run) {
  auto a = std::make_shared<CheckArgs>();
  command.add_option("PROJECT", a->project, "project file (.twinlabel)")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: all)");
  command.add_flag("--json", a->json,
                   "print the open flags as a JSON list of {sequence, id, type, first, last, severity, value, "
                   "review} (re-opened ones add reopened and note); review counts go to stderr");
  command.add_flag("--no-video", a->no_video,
                   "skip the frame-content detectors (no decoding); keeps their open flags from an earlier check");
  run = [a] { return RunCheck(*a); };
}

}  // namespace twinlabel::app
