#pragma once
// Undo/redo history of document edits (ImHex style). Every command is applied to the store immediately
// (autosave); a step is one command, a group (ApplyGroup, or BeginGroup/EndGroup, e.g. a mouse drag) or a run of
// commands with the same non-zero merge id. A group is all or nothing: ApplyGroup applies its commands in ONE store
// transaction, and a command failing inside an open BeginGroup reverts the group's earlier commands (in one
// transaction). Undo and redo of a step run in ONE store transaction.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "labelling/edit_commands.h"
#include "labelling/project_store.h"

namespace twinlabel {

class UndoStack {
 public:
  // The store must outlive the stack. At most max_steps steps are kept (the oldest are forgotten).
  explicit UndoStack(ProjectStore& store, size_t max_steps = 1000);

  // Applies `command` now and records it: into the open group, into the previous step when the merge ids match,
  // or as a new step. Clears the redo list. On failure nothing is recorded and the Status says why.
  Status Apply(std::unique_ptr<EditCommand> command);

  // Applies `commands` in order in ONE store transaction and records them as one undo step labelled `label` (or
  // adds them to the open group). When one fails, the transaction is rolled back: the store is as before, nothing
  // is recorded, and the Status names the failed command.
  Status ApplyGroup(const std::string& label, std::vector<std::unique_ptr<EditCommand>> commands);

  // Opens a group: every command applied until the matching EndGroup is one undo step labelled `label`. Groups
  // nest (only the outermost counts). A group with no command leaves no step. When a command fails inside the
  // group, the commands the group already applied are reverted, and the group refuses further commands until its
  // EndGroup (which then records nothing).
  void BeginGroup(const std::string& label);
  void EndGroup();
  bool InGroup() const { return group_depth_ > 0; }

  // Reverts the last step (its commands in reverse order). Not allowed while a group is open.
  Status Undo();
  // Re-applies the last undone step.
  Status Redo();

  bool CanUndo() const { return !undo_.empty() && !InGroup(); }
  bool CanRedo() const { return !redo_.empty() && !InGroup(); }
  // Labels of the next undo/redo step ("" when none).
  std::string UndoLabel() const;
  std::string RedoLabel() const;
  // Labels of every step: undoable ones oldest first (the last is the next undo), redoable ones in the order they
  // would be redone (the first is the next redo). For a history list.
  std::vector<std::string> UndoLabels() const;
  std::vector<std::string> RedoLabels() const;
  size_t NumUndoSteps() const { return undo_.size(); }
  size_t NumRedoSteps() const { return redo_.size(); }
  // Number of commands in the last undo step (after merging).
  size_t NumCommandsInLastStep() const;
  // Forgets the history (the document is unchanged).
  void Clear();

 private:
  struct Step {
    std::string label;
    std::vector<std::unique_ptr<EditCommand>> commands;
  };
  // Adds an applied command to a step, merging it into the step's last command when possible.
  static void AddToStep(Step& step, std::unique_ptr<EditCommand> command);
  // A command failed inside the open group: reverts what the group applied, in one transaction.
  Status AbandonGroup(const Status& failure);

  ProjectStore& store_;
  size_t max_steps_;
  std::vector<Step> undo_;
  std::vector<Step> redo_;
  int group_depth_ = 0;
  Step group_;
  std::string group_failure_;   // why the open group was abandoned ("" while it is healthy)
  uint64_t open_merge_id_ = 0;  // merge id of the last recorded step, while it may still grow
};

}  // namespace twinlabel
