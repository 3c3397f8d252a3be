#include "labelling/proposal_commands.h"

namespace twinlabel {
namespace {

// The pending proposal `id`, or an error saying why it cannot be reviewed.
StatusOr<KeyframeProposalRecord> PendingProposal(const ProjectStore& store, int64_t id) {
  auto p = store.GetKeyframeProposal(id);
  if (!p.ok()) return p.status();
  if (!p->has_value())
    return Status::Error("there is no proposal " + std::to_string(id) + " (see `twinlabel proposals PROJECT`)");
  if ((*p)->state != ProposalState::kPending)
    return Status::Error("proposal " + std::to_string(id) + " is already " + ProposalStateName((*p)->state));
  return **p;
}

std::vector<std::unique_ptr<EditCommand>> AcceptCommands(const KeyframeProposalRecord& p,
                                                         const std::optional<Rigid3>& adjusted, const std::string& note) {
  const bool was_adjusted = adjusted.has_value();
  const Rigid3 pose = adjusted.value_or(p.cam_from_twin);
  const PoseSource source = AcceptedProvenance(p, was_adjusted);
  const std::string keyframe_note = "proposal " + std::to_string(p.id) + " (" + p.start + " start, grade " + p.grade +
                                    (was_adjusted ? ", adjusted" : "") + ")";
  std::vector<std::unique_ptr<EditCommand>> commands;
  commands.push_back(std::make_unique<KeyframeCommand>(
      "Accept proposal of frame " + std::to_string(p.frame), "accept_proposal", p.sequence_id, p.frame,
      [pose, source, keyframe_note](std::optional<KeyframeRecord>& k) {
        if (!k) k = KeyframeRecord();
        k->cam_from_twin = pose;
        k->source = source;
        k->author.clear();  // the store records the accepting expert
        if (k->note.empty()) k->note = keyframe_note;
        return Status::Ok();
      }));
  commands.push_back(std::make_unique<ProposalStateCommand>(p.id, ProposalState::kAccepted, note));
  return commands;
}

}  // namespace

ProposalStateCommand::ProposalStateCommand(int64_t proposal_id, ProposalState state, std::string note)
    : proposal_id_(proposal_id), state_(state), note_(std::move(note)) {}

std::string ProposalStateCommand::Label() const {
  return std::string("Mark proposal ") + std::to_string(proposal_id_) + " " + ProposalStateName(state_);
}

Status ProposalStateCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    auto p = store.GetKeyframeProposal(proposal_id_);
    if (!p.ok()) return p.status();
    if (!p->has_value()) return Status::Error("there is no proposal " + std::to_string(proposal_id_));
    before_state_ = (*p)->state;
    before_note_ = (*p)->note;
    captured_ = true;
  }
  return store.SetKeyframeProposalState(proposal_id_, state_, note_);
}

Status ProposalStateCommand::Revert(ProjectStore& store) {
  if (!captured_) return Status::Error("cannot undo a proposal review that was never applied");
  return store.SetKeyframeProposalState(proposal_id_, before_state_, before_note_, "undo_review_proposal");
}

PoseSource AcceptedProvenance(const KeyframeProposalRecord& proposal, bool adjusted) {
  if (adjusted) return PoseSource::kManual;
  return proposal.start == "learned" ? PoseSource::kRegisteredLearned : PoseSource::kRegisteredIcp;
}

Status AcceptProposal(ProjectStore& store, UndoStack& undo, int64_t proposal_id, const std::optional<Rigid3>& adjusted,
                      const std::string& note) {
  auto p = PendingProposal(store, proposal_id);
  if (!p.ok()) return p.status();
  if (adjusted && !adjusted->IsValid()) return Status::Error("the adjusted pose is not finite");
  return undo.ApplyGroup("Accept proposal " + std::to_string(proposal_id), AcceptCommands(*p, adjusted, note));
}

Status RejectProposal(ProjectStore& store, UndoStack& undo, int64_t proposal_id, const std::string& note) {
  auto p = PendingProposal(store, proposal_id);
  if (!p.ok()) return p.status();
  return undo.Apply(std::make_unique<ProposalStateCommand>(proposal_id, ProposalState::kRejected, note));
}

StatusOr<std::vector<int64_t>> AcceptProposalsOfGrade(ProjectStore& store, UndoStack& undo, int64_t sequence_id,
                                                      const std::string& grade, const std::string& note) {
  auto pending = store.ListKeyframeProposals(sequence_id, ProposalState::kPending);
  if (!pending.ok()) return pending.status();
  std::vector<std::unique_ptr<EditCommand>> commands;
  std::vector<int64_t> ids;
  for (const KeyframeProposalRecord& p : *pending) {
    if (p.grade != grade) continue;
    for (auto& c : AcceptCommands(p, std::nullopt, note)) commands.push_back(std::move(c));
    ids.push_back(p.id);
  }
  if (ids.empty()) return ids;
  if (Status s = undo.ApplyGroup("Accept " + std::to_string(ids.size()) + " " + grade + " proposals", std::move(commands));
      !s.ok())
    return s;
  return ids;
}

}  // namespace twinlabel
