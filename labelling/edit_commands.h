#pragma once
// Edits of the project document as commands with apply/revert. Each Apply/Revert writes to the store at once
// (autosave, one transaction with its audit row). Poses are cam_from_twin (mm); frames are 0-based.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

// One undoable edit.
class EditCommand {
 public:
  virtual ~EditCommand() = default;
  // Label for menus and the history panel, e.g. "Move keyframe 300".
  virtual std::string Label() const = 0;
  // Performs the edit (first time and redo). On failure nothing is written and the command stays unapplied.
  virtual Status Apply(ProjectStore& store) = 0;
  // Restores the state seen by the first Apply.
  virtual Status Revert(ProjectStore& store) = 0;
  // Folds `next` (applied right after this one, same target) into this command so that one Revert undoes both.
  // Returns false when `next` edits something else.
  virtual bool MergeWith(const EditCommand& next) {
    (void)next;
    return false;
  }

  // Consecutive commands with the same non-zero merge id form ONE undo step (e.g. a drag: one id per drag).
  uint64_t merge_id() const { return merge_id_; }
  void set_merge_id(uint64_t id) { merge_id_ = id; }

 private:
  uint64_t merge_id_ = 0;
};

// Any edit of one keyframe: captures the keyframe (or its absence) at the first Apply, computes the new state
// with `mutate`, and writes new/old states on Apply/Revert. The factories below cover the usual edits.
class KeyframeCommand : public EditCommand {
 public:
  // Changes the record in place; reset() it to remove the keyframe. An error Status cancels the edit.
  using Mutator = std::function<Status(std::optional<KeyframeRecord>& keyframe)>;
  KeyframeCommand(std::string label, std::string action, int64_t sequence_id, int64_t frame, Mutator mutate);

  std::string Label() const override { return label_; }
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;
  // Merges edits of the same keyframe with the same action (keeps the first "before", takes the last "after").
  bool MergeWith(const EditCommand& next) override;

  int64_t sequence_id() const { return sequence_id_; }
  int64_t frame() const { return frame_; }
  const std::optional<KeyframeRecord>& before() const { return before_; }
  const std::optional<KeyframeRecord>& after() const { return after_; }

 private:
  Status Write(ProjectStore& store, const std::optional<KeyframeRecord>& state, const std::string& action);

  std::string label_;
  std::string action_;
  int64_t sequence_id_;
  int64_t frame_;
  Mutator mutate_;
  bool captured_ = false;
  bool applied_once_ = false;
  std::optional<KeyframeRecord> before_;
  std::optional<KeyframeRecord> after_;
};

// Makes frame a keyframe with `cam_from_twin` (or replaces its pose; note and phase are kept).
std::unique_ptr<KeyframeCommand> MakeSetKeyframe(int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                                                 PoseSource source = PoseSource::kManual);
// Removes the keyframe at frame (an error when there is none).
std::unique_ptr<KeyframeCommand> MakeRemoveKeyframe(int64_t sequence_id, int64_t frame);
// Changes the pose of an existing keyframe (the drag edit: consecutive ones merge).
std::unique_ptr<KeyframeCommand> MakeEditKeyframePose(int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin);
std::unique_ptr<KeyframeCommand> MakeSetKeyframeNote(int64_t sequence_id, int64_t frame, const std::string& note);
std::unique_ptr<KeyframeCommand> MakeSetKeyframePhase(int64_t sequence_id, int64_t frame, SurgicalPhase phase);

}  // namespace twinlabel
