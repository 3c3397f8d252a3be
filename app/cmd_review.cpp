// twinlabel review: list a project's anomaly flags, or review some of them (the Review tab's edit, from a script).
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "app/command.h"
#include "labelling/review_commands.h"
#include "labelling/undo_stack.h"

namespace twinlabel::app {
namespace {

struct ReviewArgs {
  std::string project, sequence, flags, note, author;
  bool all_open = false, accept = false, fixed = false, exclude = false, reopen = false, json = false;
  bool note_given = false;
};

struct Flagged {
  SequenceRecord sequence;
  AnomalyRecord flag;
};

nlohmann::json FlagJson(const Flagged& f) {
  const AnomalyRecord& a = f.flag;
  return {{"id", a.id},         {"sequence", f.sequence.name}, {"type", a.type},
          {"first", a.first},   {"last", a.last},              {"severity", a.severity},
          {"value", a.value},   {"review", ReviewStateName(a.review)}, {"note", a.note},
          {"author", a.author}, {"modified_at", a.modified_at}};
}

void PrintFlagLine(const Flagged& f) {
  const AnomalyRecord& a = f.flag;
  std::ostringstream line;
  line.precision(3);
  line << "  #" << a.id << "  " << f.sequence.name << "  " << a.type << "  frames " << a.first << "-" << a.last
       << "  severity " << a.severity << "  " << ReviewStateName(a.review);
  if (!a.author.empty()) line << " (" << a.author << ")";
  if (!a.note.empty()) line << "  note: " << a.note;
  std::cout << line.str() << "\n";
}

// "3,7,12" -> {3, 7, 12}; nullopt (with `error`) when an item is not a positive integer.
std::optional<std::vector<int64_t>> ParseIds(const std::string& list, std::string* error) {
  std::vector<int64_t> ids;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      size_t used = 0;
      const long long id = std::stoll(item, &used);
      if (used != item.size() || id <= 0) throw std::invalid_argument(item);
      ids.push_back(id);
    } catch (const std::exception&) {
      *error = "--flag takes flag ids separated by commas (see `twinlabel review PROJECT`), got '" + item + "'";
      return std::nullopt;
    }
  }
  if (ids.empty()) {
    *error = "--flag needs at least one flag id";
    return std::nullopt;
  }
  return ids;
}

int Usage(const std::string& message) {
  std::cerr << "twinlabel review: " << message << std::endl;
  return kExitUsage;
}

int RunReview(const ReviewArgs& a) {
  const int states = int(a.accept) + int(a.fixed) + int(a.exclude) + int(a.reopen);
  if (states > 1) return Usage("give one of --accept, --fixed, --exclude, --reopen");
  const bool selecting = !a.flags.empty() || a.all_open;
  if (!a.flags.empty() && a.all_open) return Usage("give --flag IDS or --all-open, not both");
  if (selecting && states == 0) return Usage("say what to mark the flags: --accept, --fixed, --exclude or --reopen");
  if (!selecting && states == 1) return Usage("say which flags: --flag ID[,ID...] or --all-open");
  if (!selecting && a.note_given) return Usage("--note goes with --flag or --all-open and a review state");
  std::string parse_error;
  std::optional<std::vector<int64_t>> ids;
  if (!a.flags.empty()) {
    ids = ParseIds(a.flags, &parse_error);
    if (!ids) return Usage(parse_error);
  }

  auto store = ProjectStore::Open(a.project, selecting ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  if (selecting && (*store)->read_only()) return Fail("cannot store reviews: " + (*store)->read_only_reason());
  if (!a.author.empty()) (*store)->set_author(a.author);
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
  std::vector<Flagged> flags;
  for (const SequenceRecord& s : sequences) {
    auto listed = (*store)->ListAnomalies(s.id);
    if (!listed.ok()) return Fail(listed.status().WithContext("sequence " + s.name));
    for (const AnomalyRecord& f : *listed) flags.push_back({s, f});
  }

  if (!selecting) {
    int64_t open = 0;
    nlohmann::json list = nlohmann::json::array();
    for (const Flagged& f : flags) {
      list.push_back(FlagJson(f));
      if (f.flag.review == ReviewState::kOpen) ++open;
    }
    if (a.json) {
      PrintJson({{"flags", list}, {"count", flags.size()}, {"open", open}});
      return kExitOk;
    }
    std::cout << flags.size() << " flags, " << open << " open\n";
    for (const Flagged& f : flags) PrintFlagLine(f);
    return kExitOk;
  }

  // The flags to review: every id must be a flag of the selected sequences (else nothing is written).
  std::vector<Flagged> chosen;
  if (ids) {
    std::set<int64_t> seen;
    for (int64_t id : *ids) {
      if (!seen.insert(id).second) continue;
      auto it = std::find_if(flags.begin(), flags.end(), [id](const Flagged& f) { return f.flag.id == id; });
      if (it == flags.end()) {
        return Fail("no flag #" + std::to_string(id) +
                    (a.sequence.empty() ? std::string(" in the project") : " in sequence " + sequences[0].name) +
                    " (list them with `twinlabel review PROJECT`); nothing was changed");
      }
      chosen.push_back(*it);
    }
  } else {
    for (const Flagged& f : flags)
      if (f.flag.review == ReviewState::kOpen) chosen.push_back(f);
  }
  const ReviewState state = a.accept   ? ReviewState::kAccepted
                            : a.fixed  ? ReviewState::kFixed
                            : a.exclude ? ReviewState::kExcluded
                                        : ReviewState::kOpen;
  // The same undoable, audited command as the Review tab, all flags in one transaction.
  std::vector<std::unique_ptr<EditCommand>> commands;
  for (const Flagged& f : chosen)
    commands.push_back(MakeReviewAnomaly(f.sequence.id, f.flag.id, state, a.note_given ? a.note : f.flag.note));
  UndoStack history(**store);
  const std::string label = "Mark " + std::to_string(chosen.size()) + " flags " + ReviewStateName(state);
  if (Status s = history.ApplyGroup(label, std::move(commands)); !s.ok())
    return Fail(s.message() + "; nothing was changed");

  nlohmann::json reviewed = nlohmann::json::array();
  std::vector<Flagged> after;
  for (const Flagged& c : chosen) {
    auto listed = (*store)->ListAnomalies(c.sequence.id);
    if (!listed.ok()) return Fail(listed.status());
    for (const AnomalyRecord& f : *listed)
      if (f.id == c.flag.id) after.push_back({c.sequence, f});
  }
  for (const Flagged& f : after) reviewed.push_back(FlagJson(f));
  if (a.json) {
    PrintJson({{"state", ReviewStateName(state)}, {"count", after.size()}, {"flags", reviewed}});
    return kExitOk;
  }
  if (after.empty()) {
    std::cout << "no open flags to review\n";
    return kExitOk;
  }
  std::cout << "marked " << after.size() << (after.size() == 1 ? " flag " : " flags ") << ReviewStateName(state)
            << "\n";
  for (const Flagged& f : after) PrintFlagLine(f);
  return kExitOk;
}

}  // namespace

void SetupReview(CLI::App& command, Runner& run) {
  auto a = std::make_shared<ReviewArgs>();
  command.add_option("PROJECT", a->project, "project file (.twinlabel)")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: all)");
  command.add_option("--flag", a->flags, "ids of the flags to review, comma-separated (from the listing)");
  command.add_flag("--all-open", a->all_open, "review every open flag (of --sequence, or of the project)");
  command.add_flag("--accept", a->accept, "mark accepted: the pose is right after all");
  command.add_flag("--fixed", a->fixed, "mark fixed: the pose was corrected");
  command.add_flag("--exclude", a->exclude, "mark excluded: leave the frames out of exports");
  command.add_flag("--reopen", a->reopen, "mark open again");
  CLI::Option* note = command.add_option("--note", a->note, "the review's note (default: keep the flag's note)");
  command.add_option("--author", a->author, "reviewer recorded in the flag and the audit log (default: the "
                                            "project's author setting, else $USER)");
  command.add_flag("--json", a->json, "print one JSON document: {flags, count, open} or {state, count, flags}");
  run = [a, note] {
    a->note_given = note->count() > 0;
    return RunReview(*a);
  };
}

}  // namespace twinlabel::app
