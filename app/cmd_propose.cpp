// twinlabel propose: run the proposal chain on frames of a sequence and store pending proposals.
// twinlabel proposals: list them, or accept / reject them (the Proposals tab's edits, from a script).
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "app/progress.h"
#include "labelling/proposal_commands.h"
#include "labelling/proposal_job.h"

namespace twinlabel::app {
namespace {

struct ProposeArgs {
  std::string project, sequence, model, card, frames;
  int64_t every = 0;
  bool suggested = false, no_tracked = false, json = false;
  int neighbour_frames = ProposeOptions().neighbour_frames;
};

StatusOr<std::vector<int64_t>> ParseList(const std::string& list, const std::string& option) {
  std::vector<int64_t> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      size_t used = 0;
      const long long v = std::stoll(item, &used);
      if (used != item.size() || v < 0) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      return Status::Error(option + " takes numbers separated by commas, got '" + item + "'");
    }
  }
  return out;
}

std::string Fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, v);
  return buffer;
}

void PrintProposalLine(const KeyframeProposalRecord& p, const std::string& sequence) {
  const nlohmann::json& f = p.figures;
  auto num = [&](const char* key) { return f.contains(key) && f[key].is_number() ? f[key].get<double>() : 0.0; };
  std::cout << "  #" << p.id << "  " << sequence << "  frame " << p.frame << "  " << p.grade << "  " << p.start
            << " start  edge RMS " << Fixed(num("edge_rms_px"), 2) << " px  matched "
            << Fixed(100 * num("matched_share"), 0) << " %  spread " << Fixed(num("start_spread_mm"), 2) << " mm  "
            << ProposalStateName(p.state);
  if (!p.reasons.empty()) {
    std::cout << "  (";
    for (size_t i = 0; i < p.reasons.size(); ++i) std::cout << (i ? "; " : "") << p.reasons[i];
    std::cout << ")";
  }
  std::cout << "\n";
}

int RunPropose(const ProposeArgs& a) {
  auto store = ProjectStore::Open(a.project);
  if (!store.ok()) return Fail(store.status());
  if ((*store)->read_only()) return Fail(a.project + " is read-only (" + (*store)->read_only_reason() + ")");
  auto sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  ProposalFrameSelection selection;
  selection.every = a.every;
  selection.suggested = a.suggested;
  if (!a.frames.empty()) {
    auto list = ParseList(a.frames, "--frames");
    if (!list.ok()) return Fail(list.status());
    selection.frames = *list;
  }
  auto frames = SelectProposalFrames(**store, *sequence, selection);
  if (!frames.ok()) return Fail(frames.status());
  if (frames->empty()) return Fail("no frame to propose (every selected frame is a keyframe already)");
  ProposeOptions options;
  options.model_path = a.model;
  options.card_path = a.card;
  options.use_tracked = !a.no_tracked;
  options.neighbour_frames = a.neighbour_frames;
  Job job("propose");
  StatusOr<std::vector<ProposeOutcome>> outcomes = Status::Error("not run");
  {
    ProgressPrinter progress(job, "propose " + sequence->name);
    job.MarkRunning();
    outcomes = ProposeKeyframes(**store, *sequence, *frames, options, &job);
    job.MarkDone();
  }
  if (!outcomes.ok()) return Fail(outcomes.status());
  nlohmann::json doc = {{"sequence", sequence->name}, {"proposals", nlohmann::json::array()},
                        {"failed", nlohmann::json::array()}};
  int proposed = 0;
  for (const ProposeOutcome& o : *outcomes) {
    if (o.proposed) {
      ++proposed;
      doc["proposals"].push_back(KeyframeProposalToJson(o.proposal));
    } else {
      doc["failed"].push_back({{"frame", o.frame}, {"error", o.error}});
    }
  }
  if (a.json) {
    PrintJson(doc);
  } else {
    std::cout << proposed << " of " << outcomes->size() << " frames of " << sequence->name
              << " proposed (pending review: `twinlabel proposals " << a.project << "`)\n";
    for (const ProposeOutcome& o : *outcomes) {
      if (o.proposed) PrintProposalLine(o.proposal, sequence->name);
      else std::cout << "  frame " << o.frame << ": no proposal (" << o.error << ")\n";
    }
  }
  return proposed > 0 ? kExitOk : kExitFailed;
}

struct ProposalsArgs {
  std::string project, sequence, accept, reject, accept_grade, note, author;
  bool json = false;
};

int RunProposals(const ProposalsArgs& a) {
  const int actions = !a.accept.empty() + !a.reject.empty() + !a.accept_grade.empty();
  if (actions > 1) {
    std::cerr << "twinlabel: choose one of --accept, --reject and --accept-grade\n";
    return kExitUsage;
  }
  auto store = ProjectStore::Open(a.project, actions ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  if (!a.author.empty()) (*store)->set_author(a.author);
  int64_t sequence_id = 0;
  if (!a.sequence.empty()) {
    auto sequence = (*store)->FindSequence(a.sequence);
    if (!sequence.ok()) return Fail(sequence.status());
    sequence_id = sequence->id;
  }
  if (actions) {
    if ((*store)->read_only()) return Fail(a.project + " is read-only (" + (*store)->read_only_reason() + ")");
    UndoStack undo(**store);
    std::vector<int64_t> done;
    if (!a.accept_grade.empty()) {
      ProposalGrade grade;
      if (!ProposalGradeFromName(a.accept_grade, &grade)) {
        std::cerr << "twinlabel: --accept-grade takes high, review or not_trusted\n";
        return kExitUsage;
      }
      if (grade == ProposalGrade::kNotTrusted) return Fail("not-trusted proposals are accepted one by one (--accept ID)");
      auto ids = AcceptProposalsOfGrade(**store, undo, sequence_id, a.accept_grade, a.note);
      if (!ids.ok()) return Fail(ids.status());
      done = *ids;
    } else {
      auto ids = ParseList(a.accept.empty() ? a.reject : a.accept, a.accept.empty() ? "--reject" : "--accept");
      if (!ids.ok()) {
        std::cerr << "twinlabel: " << ids.status().message() << "\n";
        return kExitUsage;
      }
      // One id at a time: each is its own audited step; the first failure stops (the ones before stay done).
      for (int64_t id : *ids) {
        const Status s = a.accept.empty() ? RejectProposal(**store, undo, id, a.note)
                                          : AcceptProposal(**store, undo, id, std::nullopt, a.note);
        if (!s.ok()) return Fail(s);
        done.push_back(id);
      }
    }
    const char* verb = !a.reject.empty() ? "rejected" : "accepted";
    if (a.json) PrintJson({{verb, done}});
    else std::cout << done.size() << " proposals " << verb << "\n";
    return kExitOk;
  }
  auto list = (*store)->ListKeyframeProposals(sequence_id);
  if (!list.ok()) return Fail(list.status());
  auto sequences = (*store)->ListSequences();
  if (!sequences.ok()) return Fail(sequences.status());
  auto name_of = [&](int64_t id) {
    for (const SequenceRecord& s : *sequences)
      if (s.id == id) return s.name;
    return std::to_string(id);
  };
  if (a.json) {
    nlohmann::json doc = {{"proposals", nlohmann::json::array()}};
    for (const KeyframeProposalRecord& p : *list) {
      nlohmann::json j = KeyframeProposalToJson(p);
      j["sequence"] = name_of(p.sequence_id);
      doc["proposals"].push_back(j);
    }
    PrintJson(doc);
    return kExitOk;
  }
  int pending = 0;
  for (const KeyframeProposalRecord& p : *list) pending += p.state == ProposalState::kPending;
  std::cout << list->size() << " proposals, " << pending << " pending\n";
  for (const KeyframeProposalRecord& p : *list) PrintProposalLine(p, name_of(p.sequence_id));
  return kExitOk;
}

}  // namespace

void SetupPropose(CLI::App& command, Runner& run) {
  auto a = std::make_shared<ProposeArgs>();
  command.add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  command.add_option("--model", a->model, "ONNX pose network whose prediction is a start (card beside it)");
  command.add_option("--card", a->card, "the model's card (default: <model>.card.json)");
  auto every = command.add_option("--every", a->every, "propose every N-th frame")->check(CLI::PositiveNumber);
  auto frames = command.add_option("--frames", a->frames, "propose these frames, e.g. 0,300,600");
  auto suggested = command.add_flag("--suggested", a->suggested, "propose the keyframe suggestions' frames");
  every->excludes(frames)->excludes(suggested);
  frames->excludes(suggested);
  command.add_flag("--no-tracked", a->no_tracked, "do not use the frames' tracked poses as starts");
  command
      .add_option("--neighbour-frames", a->neighbour_frames,
                  "also start from the nearest proposals of this run not graded not_trusted, up to N frames before and "
                  "(for a proposal graded not_trusted, in a second pass) after (0 = off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command.add_flag("--json", a->json, "print one JSON document");
  run = [a] { return RunPropose(*a); };
}

void SetupProposals(CLI::App& command, Runner& run) {
  auto a = std::make_shared<ProposalsArgs>();
  command.add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  command.add_option("--sequence", a->sequence, "only this sequence (name or id)");
  command.add_option("--accept", a->accept, "accept proposals (ids, comma-separated): each becomes a keyframe");
  command.add_option("--reject", a->reject, "reject proposals (ids, comma-separated)");
  command.add_option("--accept-grade", a->accept_grade, "accept every pending proposal of this grade (high, review)");
  command.add_option("--note", a->note, "note stored with the review");
  command.add_option("--author", a->author, "who reviews (default: the project's author)");
  command.add_flag("--json", a->json, "print one JSON document");
  run = [a] { return RunProposals(*a); };
}

}  // namespace twinlabel::app
