#include "labelling/keyframe_proposals.h"

namespace twinlabel {

const char* ProposalStateName(ProposalState state) {
  switch (state) {
    case ProposalState::kPending: return "pending";
    case ProposalState::kAccepted: return "accepted";
    case ProposalState::kRejected: return "rejected";
  }
  return "pending";
}

std::optional<ProposalState> ProposalStateFromName(const std::string& name) {
  for (ProposalState s : {ProposalState::kPending, ProposalState::kAccepted, ProposalState::kRejected})
    if (name == ProposalStateName(s)) return s;
  return std::nullopt;
}

nlohmann::json KeyframeProposalToJson(const KeyframeProposalRecord& r) {
  const Eigen::Matrix3d R = r.cam_from_twin.RotationMatrix();
  nlohmann::json rot = nlohmann::json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rot.push_back(R(i, j));
  const Eigen::Vector3d& t = r.cam_from_twin.translation;
  return {{"id", r.id},           {"sequence_id", r.sequence_id},
          {"frame", r.frame},     {"cam_from_twin", {{"R", rot}, {"t", {t.x(), t.y(), t.z()}}}},
          {"start", r.start},     {"grade", r.grade},
          {"figures", r.figures}, {"reasons", r.reasons},
          {"state", ProposalStateName(r.state)}, {"note", r.note},
          {"author", r.author},   {"created_at", r.created_at},
          {"modified_at", r.modified_at}};
}

}  // namespace twinlabel
