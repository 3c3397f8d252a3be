#pragma once
// Undoable review of an anomaly flag: the expert accepts it (the pose is right after all), marks it fixed,
// excludes the frames from export, or re-opens it; Revert restores the previous state, note and reviewed digest.
// The review records the digest of the poses under the flag (labelling/review_digest.h), so that a later check
// keeps it while those poses are unchanged.
#include <cstdint>
#include <memory>
#include <string>

#include "labelling/edit_commands.h"

namespace twinlabel {

class ReviewAnomalyCommand : public EditCommand {
 public:
  ReviewAnomalyCommand(int64_t sequence_id, int64_t anomaly_id, ReviewState state, std::string note);

  std::string Label() const override;
  // Captures the flag's state and note at the first Apply; fails (nothing written) when the flag is gone.
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;

  int64_t anomaly_id() const { return anomaly_id_; }

 private:
  int64_t sequence_id_;
  int64_t anomaly_id_;
  ReviewState state_;
  std::string note_;
  bool captured_ = false;
  ReviewState before_state_ = ReviewState::kOpen;
  std::string before_note_;
  std::string before_digest_;
  std::string type_;
  int64_t first_ = 0;
};

std::unique_ptr<ReviewAnomalyCommand> MakeReviewAnomaly(int64_t sequence_id, int64_t anomaly_id, ReviewState state,
                                                        const std::string& note = "");

}  // namespace twinlabel
