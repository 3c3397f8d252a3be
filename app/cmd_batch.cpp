// twinlabel batch MANIFEST --step track|check|export|render [--jobs N]: one step over many projects, each run as a
// child `twinlabel` process (app/batch_units.h), resumable through a state journal (app/batch_manifest.h).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "app/batch_manifest.h"
#include "app/batch_units.h"
#include "app/command.h"
#include "app/progress.h"
#include "core/job.h"
#include "labelling/project_store.h"

namespace twinlabel::app {
namespace {
namespace fs = std::filesystem;

struct BatchCliOptions {
  std::string manifest;
  std::string step;
  int jobs = 1;
  std::string out;
  std::string format = "regression";
  int size = 224;
  int threads = 1;
  std::string state;
  bool json = false;
};

enum class Outcome { kDone, kUpToDate, kFailed };

const char* OutcomeName(Outcome o) {
  return o == Outcome::kDone ? "done" : o == Outcome::kUpToDate ? "up_to_date" : "failed";
}

struct ProjectRun {
  BatchProject project;
  std::string step_key;
  std::string created_at;
  std::vector<ChildCommand> commands;
  std::vector<std::string> outputs;  // files or folders the step leaves (export, render)
  Outcome outcome = Outcome::kUpToDate;
  int exit_code = 0;
  double seconds = 0.0;
  double cpu_seconds = 0.0;
  std::string message;  // why it failed
  nlohmann::json detail = nlohmann::json::object();
};

std::string LastLine(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return "";
  std::string last, line;
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), f)) {
    line += buf;
    if (line.empty() || line.back() != '\n') continue;
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    if (line.find_first_not_of(" \t") != std::string::npos) last = line;
    line.clear();
  }
  if (line.find_first_not_of(" \t\n") != std::string::npos) last = line;
  std::fclose(f);
  return last;
}

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
}

// What the step's commands printed, in a few figures for the summary.
nlohmann::json Detail(const std::string& step, const std::vector<ChildCommand>& commands) {
  nlohmann::json d = nlohmann::json::object();
  auto add = [&](const char* key, int64_t n) { d[key] = d.value(key, int64_t{0}) + n; };
  for (const ChildCommand& c : commands) {
    const nlohmann::json j = ReadJsonFile(c.stdout_path);
    if (step == "track" && j.is_object()) {
      add("frames_written", j.value("frames_written", int64_t{0}));
      add("tasks_tracked", j.value("tasks_tracked", int64_t{0}));
      add("tasks_up_to_date", j.value("tasks_up_to_date", int64_t{0}));
    } else if (step == "check" && j.is_array()) {
      add("open_flags", static_cast<int64_t>(j.size()));
    } else if (step == "export" && j.is_object()) {
      add("frames_written", j.value("frames_written", int64_t{0}));
      add("frames_verified_existing", j.value("frames_verified_existing", int64_t{0}));
    } else if (step == "render" && j.is_object()) {
      add("frames", j.value("frames", int64_t{0}));
    }
  }
  return d;
}

std::string DetailText(const nlohmann::json& d) {
  std::string text;
  for (auto it = d.begin(); it != d.end(); ++it)
    text += (text.empty() ? "" : " ") + it.key() + "=" + it.value().dump();
  return text;
}

// Plans one project: its step key and commands, or up to date / failed without a child.
void PlanProject(const BatchCliOptions& o, const BatchState& state, const std::string& logs, ProjectRun& run) {
  const std::string& path = run.project.path;
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(path, OpenMode::kReadOnly);
  if (!store.ok()) {
    run.outcome = Outcome::kFailed;
    run.exit_code = kExitFailed;
    run.message = store.status().message();
    return;
  }
  StatusOr<std::optional<std::string>> created = (*store)->GetSetting("created_at");
  StatusOr<int64_t> audit = (*store)->LastAuditId();
  StatusOr<std::vector<SequenceRecord>> sequences = (*store)->ListSequences();
  if (!created.ok() || !audit.ok() || !sequences.ok()) {
    run.outcome = Outcome::kFailed;
    run.exit_code = kExitFailed;
    run.message = !created.ok() ? created.status().message()
                  : !audit.ok() ? audit.status().message()
                                : sequences.status().message();
    return;
  }
  run.created_at = created->value_or("");
  const std::string label = run.project.label;
  auto command = [&](std::vector<std::string> args, const std::string& tag) {
    const std::string stem = (fs::path(logs) / (label + "." + o.step + tag)).string();
    run.commands.push_back({std::move(args), stem + ".out.json", stem + ".err.log"});
  };
  if (o.step == "track") {
    run.step_key = "track";
    for (const SequenceRecord& s : *sequences) {
      command({"track", path, "--sequence", std::to_string(s.id), "--threads", std::to_string(o.threads), "--json"},
              "." + std::to_string(s.id));
    }
  } else if (o.step == "check") {
    run.step_key = "check";
    command({"check", path, "--json"}, "");
  } else if (o.step == "export") {
    const std::string dir = (fs::path(o.out) / label).string();
    run.step_key = "export:" + o.format + ":" + std::to_string(o.size) + ":" + dir;
    run.outputs.push_back(dir);
    command({"export", path, "--format", o.format, "--size", std::to_string(o.size), "--out", dir, "--json"}, "");
  } else {  // render
    run.step_key = "render:" + o.out;
    for (const SequenceRecord& s : *sequences) {
      const std::string file =
          (fs::path(o.out) / (label + (sequences->size() > 1 ? "." + s.name : std::string()) + ".mp4")).string();
      run.outputs.push_back(file);
      command({"render", path, "--sequence", std::to_string(s.id), "--out", file, "--json"},
              "." + std::to_string(s.id));
    }
  }
  if (run.commands.empty()) {
    run.outcome = Outcome::kFailed;
    run.exit_code = kExitFailed;
    run.message = "the project has no sequence";
    return;
  }
  const BatchStateEntry* done = state.Find(path, run.step_key);
  bool outputs_there = true;
  std::error_code ec;
  for (const std::string& out : run.outputs) outputs_there = outputs_there && fs::exists(out, ec);
  if (done && done->audit_id == *audit && done->project_created_at == run.created_at && outputs_there) {
    run.outcome = Outcome::kUpToDate;
    run.message = "unchanged since " + done->finished_at;
    run.commands.clear();
    return;
  }
  run.outcome = Outcome::kDone;  // until it fails
}

void PrintTable(const std::vector<ProjectRun>& runs) {
  size_t width = 7;
  for (const ProjectRun& r : runs) width = std::max(width, r.project.label.size());
  std::printf("%-*s  %-10s  %8s  %8s  %s\n", static_cast<int>(width), "project", "state", "wall_s", "cpu_s", "detail");
  for (const ProjectRun& r : runs) {
    std::string detail = r.outcome == Outcome::kFailed ? r.message : DetailText(r.detail);
    if (r.outcome == Outcome::kUpToDate) detail = r.message;
    std::printf("%-*s  %-10s  %8.2f  %8.2f  %s\n", static_cast<int>(width), r.project.label.c_str(),
                OutcomeName(r.outcome), r.seconds, r.cpu_seconds, detail.c_str());
  }
}

int RunBatch(const BatchCliOptions& o) {
  if ((o.step == "export" || o.step == "render") && o.out.empty()) {
    std::cerr << "twinlabel: batch --step " << o.step << " needs --out DIR" << std::endl;
    return kExitUsage;
  }
  const auto start = std::chrono::steady_clock::now();
  StatusOr<BatchManifest> manifest = ReadBatchManifest(o.manifest);
  if (!manifest.ok()) return Fail(manifest.status());
  for (const std::string& w : manifest->warnings) std::cerr << "twinlabel: warning: " << w << std::endl;
  StatusOr<BatchState> state = BatchState::Load(o.state.empty() ? manifest->default_state : o.state);
  if (!state.ok()) return Fail(state.status());
  const std::string logs = state->path() + ".logs";
  std::error_code ec;
  fs::create_directories(logs, ec);
  if (ec) return Fail("cannot make the log folder " + logs + ": " + ec.message());
  BatchCliOptions options = o;
  if (!o.out.empty()) {
    options.out = fs::absolute(o.out).lexically_normal().string();
    fs::create_directories(options.out, ec);
    if (ec) return Fail("cannot make the output folder " + o.out + ": " + ec.message());
  }

  std::vector<ProjectRun> runs(manifest->projects.size());
  Job job("batch");
  job.SetTotal(static_cast<int64_t>(runs.size()));
  std::vector<std::vector<ChildCommand>> units(runs.size());
  std::vector<size_t> unit_run;  // unit -> run
  for (size_t i = 0; i < runs.size(); ++i) {
    runs[i].project = manifest->projects[i];
    PlanProject(options, *state, logs, runs[i]);
    if (runs[i].commands.empty()) {
      job.Advance();
      continue;
    }
    units[unit_run.size()] = runs[i].commands;
    unit_run.push_back(i);
  }
  units.resize(unit_run.size());
  int failed = 0;
  {
    ProgressPrinter progress(job, "batch " + o.step);
    RunUnits(units, o.jobs, [&](size_t unit, const UnitOutcome& outcome) {
      ProjectRun& r = runs[unit_run[unit]];
      r.seconds = outcome.wall_seconds;
      r.cpu_seconds = outcome.cpu_seconds;
      r.exit_code = outcome.exit_code;
      r.detail = Detail(o.step, r.commands);
      if (outcome.commands_run == r.commands.size()) {
        StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(r.project.path, OpenMode::kReadOnly);
        StatusOr<int64_t> audit = store.ok() ? (*store)->LastAuditId() : StatusOr<int64_t>(store.status());
        Status recorded = audit.ok() ? state->Append({r.project.path, r.step_key, r.created_at, *audit,
                                                      NowIso8601(), r.seconds})
                                     : audit.status();
        if (!recorded.ok()) std::cerr << "twinlabel: warning: " << recorded.message() << std::endl;
      } else {
        const ChildCommand& c = r.commands[outcome.commands_run];
        r.outcome = Outcome::kFailed;
        std::string why = LastLine(c.stderr_path);
        if (outcome.exit_code < 0) why = "killed by a signal, or could not start";
        else if (why.empty()) why = "exit " + std::to_string(outcome.exit_code);
        r.message = why + " (log: " + c.stderr_path + ")";
      }
      job.Advance();
      job.SetStatusText(r.project.label + " " + OutcomeName(r.outcome));
    });
  }
  int done = 0, up_to_date = 0;
  double cpu = 0.0;
  for (const ProjectRun& r : runs) {
    if (r.outcome == Outcome::kFailed) {
      ++failed;
      std::cerr << "twinlabel: batch: project " << r.project.path << " failed (" << o.step << "): " << r.message
                << std::endl;
    }
    if (r.outcome == Outcome::kDone) ++done;
    if (r.outcome == Outcome::kUpToDate) ++up_to_date;
    cpu += r.cpu_seconds;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const ProjectRun& r : runs) {
      nlohmann::json j = {{"project", r.project.path}, {"label", r.project.label}, {"state", OutcomeName(r.outcome)},
                          {"seconds", r.seconds},       {"cpu_seconds", r.cpu_seconds}, {"detail", r.detail}};
      if (!r.message.empty()) j["message"] = r.message;
      if (r.outcome == Outcome::kFailed) j["exit_code"] = r.exit_code;
      list.push_back(std::move(j));
    }
    PrintJson({{"step", o.step},       {"jobs", o.jobs},         {"projects", runs.size()},
               {"done", done},         {"up_to_date", up_to_date}, {"failed", failed},
               {"seconds", seconds},   {"cpu_seconds", cpu},     {"state", state->path()},
               {"project_list", list}});
  } else {
    PrintTable(runs);
    std::printf("%zu projects: %d done, %d up to date, %d failed; %.2f s wall, %.2f s CPU (state: %s)\n",
                runs.size(), done, up_to_date, failed, seconds, cpu, state->path().c_str());
  }
  return failed > 0 ? kExitFailed : kExitOk;
}

}  // namespace

void SetupBatch(CLI::App& command, Runner& run) {
  auto o = std::make_shared<BatchCliOptions>();
  command.add_option("MANIFEST", o->manifest, "text file with one project path per line, or a folder of projects")
      ->required();
  command.add_option("--step", o->step, "track | check | export | render")
      ->required()
      ->check(CLI::IsMember({"track", "check", "export", "render"}));
  command.add_option("--jobs", o->jobs, "projects run at once (child processes)")->check(CLI::Range(1, 256));
  command.add_option("--out", o->out, "export / render: output folder (one sub-folder or video per project)");
  command.add_option("--format", o->format, "export: regression | bop | csv")
      ->check(CLI::IsMember({"regression", "bop", "csv"}))
      ->capture_default_str();
  command.add_option("--size", o->size, "export: regression image size")->capture_default_str();
  command.add_option("--threads", o->threads, "track: worker threads per project")->check(CLI::Range(1, 256));
  command.add_option("--state", o->state,
                     "state journal (default: MANIFEST.batch-state, or FOLDER/.twinlabel-batch-state)");
  command.add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunBatch(*o); };
}

}  // namespace twinlabel::app
