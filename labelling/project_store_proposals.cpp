// ProjectStore: keyframe proposals pending an expert's confirmation (schema v6), and the workstation's events in
// the audit log (when a frame or proposal was opened).
#include <nlohmann/json.hpp>

#include "labelling/project_store.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

constexpr const char* kProposalColumns =
    "id, sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, start, grade, figures, reasons, state, note, author, "
    "created_at, modified_at";

std::string Target(int64_t proposal_id) { return "proposal " + std::to_string(proposal_id); }

KeyframeProposalRecord ReadProposalRow(const sqlite::Statement& s) {
  KeyframeProposalRecord r;
  r.id = s.Int(0);
  r.sequence_id = s.Int(1);
  r.frame = s.Int(2);
  r.cam_from_twin.rotation = Eigen::Quaterniond(s.Real(3), s.Real(4), s.Real(5), s.Real(6));
  r.cam_from_twin.translation = Eigen::Vector3d(s.Real(7), s.Real(8), s.Real(9));
  r.start = s.Text(10);
  r.grade = s.Text(11);
  r.figures = nlohmann::json::parse(s.Text(12), nullptr, false);
  if (!r.figures.is_object()) r.figures = nlohmann::json::object();
  const nlohmann::json reasons = nlohmann::json::parse(s.Text(13), nullptr, false);
  if (reasons.is_array())
    for (const auto& x : reasons)
      if (x.is_string()) r.reasons.push_back(x.get<std::string>());
  r.state = ProposalStateFromName(s.Text(14)).value_or(ProposalState::kPending);
  r.note = s.Text(15);
  r.author = s.Text(16);
  r.created_at = s.Text(17);
  r.modified_at = s.Text(18);
  return r;
}

std::optional<KeyframeProposalRecord> SelectProposal(sqlite3* db, int64_t id) {
  sqlite::Statement get(db, std::string("SELECT ") + kProposalColumns + " FROM keyframe_proposals WHERE id = ?");
  get.BindInt(1, id);
  if (!get.Step()) return std::nullopt;
  return ReadProposalRow(get);
}

}  // namespace

StatusOr<std::vector<int64_t>> ProjectStore::AddKeyframeProposals(const std::vector<KeyframeProposalRecord>& proposals) {
  std::lock_guard lock(mutex_);
  const std::string what = "store " + std::to_string(proposals.size()) + " keyframe proposals";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> StatusOr<std::vector<int64_t>> {
    sqlite::Transaction transaction(db_, &depth_);
    const std::string now = NowIso8601();
    std::vector<int64_t> ids;
    nlohmann::json summary = nlohmann::json::array();
    for (const KeyframeProposalRecord& p : proposals) {
      const SequenceRecord seq = LoadSequence(p.sequence_id);
      if (p.frame < 0 || (seq.frame_count > 0 && p.frame >= seq.frame_count))
        Refuse("frame " + std::to_string(p.frame) + " is outside sequence '" + seq.name + "'");
      if (!p.cam_from_twin.IsValid()) Refuse("the proposed pose of frame " + std::to_string(p.frame) + " is not finite");
      if (p.grade != "high" && p.grade != "review" && p.grade != "not_trusted") Refuse("unknown grade '" + p.grade + "'");
      sqlite::Statement supersede(db_, "UPDATE keyframe_proposals SET state = 'rejected', note = 'superseded', "
                                       "modified_at = ? WHERE sequence_id = ? AND frame = ? AND state = 'pending'");
      supersede.BindText(1, now).BindInt(2, p.sequence_id).BindInt(3, p.frame);
      supersede.Run();
      sqlite::Statement put(db_, "INSERT INTO keyframe_proposals (sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, "
                                 "start, grade, figures, reasons, state, note, author, created_at, modified_at) "
                                 "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,'pending',?,?,?,?)");
      const Rigid3& T = p.cam_from_twin;
      put.BindInt(1, p.sequence_id).BindInt(2, p.frame);
      put.BindReal(3, T.rotation.w()).BindReal(4, T.rotation.x()).BindReal(5, T.rotation.y());
      put.BindReal(6, T.rotation.z()).BindReal(7, T.translation.x()).BindReal(8, T.translation.y());
      put.BindReal(9, T.translation.z()).BindText(10, p.start).BindText(11, p.grade);
      put.BindText(12, p.figures.dump()).BindText(13, nlohmann::json(p.reasons).dump()).BindText(14, p.note);
      put.BindText(15, p.author.empty() ? author_ : p.author).BindText(16, now).BindText(17, now);
      put.Run();
      ids.push_back(sqlite3_last_insert_rowid(db_));
      summary.push_back({{"id", ids.back()}, {"sequence_id", p.sequence_id}, {"frame", p.frame}, {"grade", p.grade}});
    }
    Audit("propose_keyframes", "proposals", "null", summary.dump());
    transaction.Commit();
    return ids;
  });
}

StatusOr<std::optional<KeyframeProposalRecord>> ProjectStore::GetKeyframeProposal(int64_t proposal_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read proposal", [&]() -> StatusOr<std::optional<KeyframeProposalRecord>> {
    return SelectProposal(db_, proposal_id);
  });
}

StatusOr<std::vector<KeyframeProposalRecord>> ProjectStore::ListKeyframeProposals(
    int64_t sequence_id, std::optional<ProposalState> state) const {
  std::lock_guard lock(mutex_);
  return Guarded("read proposals", [&]() -> StatusOr<std::vector<KeyframeProposalRecord>> {
    sqlite::Statement get(db_, std::string("SELECT ") + kProposalColumns +
                                   " FROM keyframe_proposals WHERE (? = 0 OR sequence_id = ?) AND (? = '' OR state = ?) "
                                   "ORDER BY sequence_id, frame, id");
    const std::string s = state ? ProposalStateName(*state) : "";
    get.BindInt(1, sequence_id).BindInt(2, sequence_id).BindText(3, s).BindText(4, s);
    std::vector<KeyframeProposalRecord> out;
    while (get.Step()) out.push_back(ReadProposalRow(get));
    return out;
  });
}

Status ProjectStore::SetKeyframeProposalState(int64_t proposal_id, ProposalState state, const std::string& note,
                                              const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "review proposal " + std::to_string(proposal_id);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const std::optional<KeyframeProposalRecord> before = SelectProposal(db_, proposal_id);
    if (!before) Refuse("there is no proposal " + std::to_string(proposal_id));
    KeyframeProposalRecord after = *before;
    after.state = state;
    after.note = note;
    after.author = author_;
    after.modified_at = NowIso8601();
    sqlite::Statement put(db_, "UPDATE keyframe_proposals SET state = ?, note = ?, author = ?, modified_at = ? "
                               "WHERE id = ?");
    put.BindText(1, ProposalStateName(state)).BindText(2, note).BindText(3, author_).BindText(4, after.modified_at);
    put.BindInt(5, proposal_id);
    put.Run();
    Audit(action, Target(proposal_id), KeyframeProposalToJson(*before).dump(), KeyframeProposalToJson(after).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::RecordEvent(const std::string& action, const std::string& target, const std::string& detail_json) {
  std::lock_guard lock(mutex_);
  const std::string what = "record " + action;
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    // An event changes no document state: before "{}", unlike the "null" of an insert or a removal.
    Audit(action, target, "{}", detail_json);
    transaction.Commit();
    return Status::Ok();
  });
}

}  // namespace twinlabel
