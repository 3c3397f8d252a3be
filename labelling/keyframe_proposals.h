#pragma once
// Keyframe proposals kept in the project (schema v6): poses the proposal chain (tracking/keyframe_proposal.h)
// found for frames, pending until an expert accepts one (then it becomes a keyframe) or rejects it. They are not
// keyframes, not tracked poses, and never exported. Poses are cam_from_twin (OpenCV camera, mm).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"

namespace twinlabel {

enum class ProposalState { kPending = 0, kAccepted = 1, kRejected = 2 };
// "pending", "accepted", "rejected".
const char* ProposalStateName(ProposalState state);
std::optional<ProposalState> ProposalStateFromName(const std::string& name);

struct KeyframeProposalRecord {
  int64_t id = 0;  // assigned by the store
  int64_t sequence_id = 0;
  int64_t frame = 0;
  Rigid3 cam_from_twin;
  std::string start;  // where the chain started: "learned", "tracked", "given"
  std::string grade;  // "high", "review", "not_trusted" (tracking/proposal_grade.h)
  nlohmann::json figures = nlohmann::json::object();  // verification figures (numbers, by name)
  std::vector<std::string> reasons;                   // why it is not high
  ProposalState state = ProposalState::kPending;
  std::string note;
  std::string author;      // who proposed it (the store's author when empty), later who accepted / rejected it
  std::string created_at;  // set by the store
  std::string modified_at;
};

// The record as JSON (for the audit log and `twinlabel proposals --json`): pose as {"R": [9 row-major], "t": [3]}.
nlohmann::json KeyframeProposalToJson(const KeyframeProposalRecord& record);

}  // namespace twinlabel
