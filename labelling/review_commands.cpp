#include "labelling/review_commands.h"

namespace twinlabel {

ReviewAnomalyCommand::ReviewAnomalyCommand(int64_t sequence_id, int64_t anomaly_id, ReviewState state,
                                           std::string note)
    : sequence_id_(sequence_id), anomaly_id_(anomaly_id), state_(state), note_(std::move(note)) {}

std::string ReviewAnomalyCommand::Label() const {
  std::string what = type_.empty() ? "flag " + std::to_string(anomaly_id_) : type_ + " at " + std::to_string(first_);
  return std::string("Mark ") + what + " " + ReviewStateName(state_);
}

Status ReviewAnomalyCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    auto flags = store.ListAnomalies(sequence_id_);
    if (!flags.ok()) return flags.status();
    bool found = false;
    for (const AnomalyRecord& a : *flags) {
      if (a.id != anomaly_id_) continue;
      before_state_ = a.review;
      before_note_ = a.note;
      before_digest_ = a.reviewed_digest;
      type_ = a.type;
      first_ = a.first;
      found = true;
    }
    if (!found) {
      return Status::Error("flag " + std::to_string(anomaly_id_) +
                           " is no longer in the project (the check was run again); nothing was changed");
    }
    captured_ = true;
  }
  return store.ReviewAnomaly(anomaly_id_, state_, note_);
}

Status ReviewAnomalyCommand::Revert(ProjectStore& store) {
  if (!captured_) return Status::Error("cannot undo a review that was never applied");
  return store.ReviewAnomaly(anomaly_id_, before_state_, before_note_, before_digest_);
}

std::unique_ptr<ReviewAnomalyCommand> MakeReviewAnomaly(int64_t sequence_id, int64_t anomaly_id, ReviewState state,
                                                        const std::string& note) {
  return std::make_unique<ReviewAnomalyCommand>(sequence_id, anomaly_id, state, note);
}

}  // namespace twinlabel
