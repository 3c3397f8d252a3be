#pragma once
// Accepting and rejecting keyframe proposals as undoable edits. Accept writes the frame's keyframe (provenance
// registered_learned for a proposal that started from the network, registered_icp for one that started from a
// tracked or given pose — the contour snap is an ICP-like refinement —, manual when the expert adjusted the pose
// before accepting) and marks the proposal accepted, as ONE undo step and one store transaction; the keyframe is
// audited as "accept_proposal". Reject marks it rejected (undoable). The CLI (`twinlabel proposals`) and the GUI's
// Proposals tab both call these.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "labelling/edit_commands.h"
#include "labelling/undo_stack.h"

namespace twinlabel {

// Changes a proposal's state and note; Revert restores the previous ones.
class ProposalStateCommand : public EditCommand {
 public:
  ProposalStateCommand(int64_t proposal_id, ProposalState state, std::string note);
  std::string Label() const override;
  // Captures the proposal at the first Apply; fails (nothing written) when it is gone.
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;

 private:
  int64_t proposal_id_;
  ProposalState state_;
  std::string note_;
  bool captured_ = false;
  ProposalState before_state_ = ProposalState::kPending;
  std::string before_note_;
};

// The provenance an accepted proposal's keyframe gets (see above).
PoseSource AcceptedProvenance(const KeyframeProposalRecord& proposal, bool adjusted);

// Accepts a pending proposal: its pose, or `adjusted_cam_from_twin` when the expert moved it (provenance manual).
Status AcceptProposal(ProjectStore& store, UndoStack& undo, int64_t proposal_id,
                      const std::optional<Rigid3>& adjusted_cam_from_twin = std::nullopt, const std::string& note = "");
// Rejects a pending proposal.
Status RejectProposal(ProjectStore& store, UndoStack& undo, int64_t proposal_id, const std::string& note = "");
// Accepts every pending proposal of `grade` (e.g. "high") of a sequence (0: all) as one undo step; returns the
// ids accepted (none is not an error).
StatusOr<std::vector<int64_t>> AcceptProposalsOfGrade(ProjectStore& store, UndoStack& undo, int64_t sequence_id,
                                                      const std::string& grade, const std::string& note = "");

}  // namespace twinlabel
