#include "labelling/undo_stack.h"

#include <utility>

namespace twinlabel {

UndoStack::UndoStack(ProjectStore& store, size_t max_steps) : store_(store), max_steps_(max_steps ? max_steps : 1) {}

void UndoStack::AddToStep(Step& step, std::unique_ptr<EditCommand> command) {
  if (!step.commands.empty() && step.commands.back()->MergeWith(*command)) return;
  if (step.label.empty()) step.label = command->Label();
  step.commands.push_back(std::move(command));
}

Status UndoStack::Apply(std::unique_ptr<EditCommand> command) {
  if (!command) throw std::invalid_argument("UndoStack::Apply: null command");
  if (InGroup() && !group_failure_.empty())
    return Status::Error("'" + group_.label + "' was cancelled: " + group_failure_);
  if (Status s = command->Apply(store_); !s.ok()) {
    if (InGroup()) return AbandonGroup(s);
    return s;
  }
  redo_.clear();
  if (InGroup()) {
    AddToStep(group_, std::move(command));
    return Status::Ok();
  }
  const uint64_t id = command->merge_id();
  if (id != 0 && id == open_merge_id_ && !undo_.empty()) {
    AddToStep(undo_.back(), std::move(command));
    return Status::Ok();
  }
  Step step;
  AddToStep(step, std::move(command));
  undo_.push_back(std::move(step));
  open_merge_id_ = id;
  if (undo_.size() > max_steps_) undo_.erase(undo_.begin());
  return Status::Ok();
}

Status UndoStack::AbandonGroup(const Status& failure) {
  group_failure_ = failure.message();
  if (group_.commands.empty()) return failure;
  Status reverted = store_.RunInTransaction([&]() -> Status {
    for (auto it = group_.commands.rbegin(); it != group_.commands.rend(); ++it)
      if (Status r = (*it)->Revert(store_); !r.ok()) return r;
    return Status::Ok();
  });
  if (!reverted.ok()) {
    // The earlier edits stay applied: keep them as the group's step so that they can still be undone.
    return Status::Error(failure.message() + "; reverting the earlier edits of '" + group_.label +
                         "' failed too (they stay, undoable): " + reverted.message());
  }
  group_.commands.clear();
  return failure.WithContext("'" + group_.label + "' was cancelled, nothing of it was kept");
}

Status UndoStack::ApplyGroup(const std::string& label, std::vector<std::unique_ptr<EditCommand>> commands) {
  for (const auto& command : commands)
    if (!command) throw std::invalid_argument("UndoStack::ApplyGroup: null command");
  if (commands.empty()) return Status::Ok();
  if (InGroup() && !group_failure_.empty())
    return Status::Error("'" + group_.label + "' was cancelled: " + group_failure_);
  Status applied = store_.RunInTransaction([&]() -> Status {
    for (size_t i = 0; i < commands.size(); ++i) {
      Status s = commands[i]->Apply(store_);
      if (s.ok()) continue;
      // The transaction's rollback undoes the store writes; reverting the applied commands also undoes what some
      // commands keep outside the store (a session's draft poses). Their own errors change nothing here.
      for (size_t k = i; k-- > 0;) (void)commands[k]->Revert(store_);
      return s.WithContext(commands[i]->Label());
    }
    return Status::Ok();
  });
  if (!applied.ok()) return applied.WithContext(label);  // rolled back: the store is as before
  BeginGroup(label);
  for (auto& command : commands) AddToStep(group_, std::move(command));
  EndGroup();
  return Status::Ok();
}

void UndoStack::BeginGroup(const std::string& label) {
  if (group_depth_++ == 0) {
    group_ = Step();
    group_.label = label;
    group_failure_.clear();
  }
}

void UndoStack::EndGroup() {
  if (group_depth_ == 0) throw std::logic_error("UndoStack::EndGroup without BeginGroup");
  if (--group_depth_ > 0) return;
  open_merge_id_ = 0;
  group_failure_.clear();
  if (group_.commands.empty()) return;
  redo_.clear();
  undo_.push_back(std::move(group_));
  group_ = Step();
  if (undo_.size() > max_steps_) undo_.erase(undo_.begin());
}

Status UndoStack::Undo() {
  if (InGroup()) return Status::Error("finish the current edit before undoing");
  if (undo_.empty()) return Status::Error("nothing to undo");
  Step& step = undo_.back();
  Status s = store_.RunInTransaction([&]() -> Status {
    for (auto it = step.commands.rbegin(); it != step.commands.rend(); ++it)
      if (Status r = (*it)->Revert(store_); !r.ok()) return r;
    return Status::Ok();
  });
  if (!s.ok()) return s.WithContext("undo " + step.label);
  redo_.push_back(std::move(step));
  undo_.pop_back();
  open_merge_id_ = 0;
  return Status::Ok();
}

Status UndoStack::Redo() {
  if (InGroup()) return Status::Error("finish the current edit before redoing");
  if (redo_.empty()) return Status::Error("nothing to redo");
  Step& step = redo_.back();
  Status s = store_.RunInTransaction([&]() -> Status {
    for (auto& command : step.commands)
      if (Status r = command->Apply(store_); !r.ok()) return r;
    return Status::Ok();
  });
  if (!s.ok()) return s.WithContext("redo " + step.label);
  undo_.push_back(std::move(step));
  redo_.pop_back();
  open_merge_id_ = 0;
  return Status::Ok();
}

std::string UndoStack::UndoLabel() const { return undo_.empty() ? "" : undo_.back().label; }
std::string UndoStack::RedoLabel() const { return redo_.empty() ? "" : redo_.back().label; }
std::vector<std::string> UndoStack::UndoLabels() const {
  std::vector<std::string> labels;
  for (const Step& step : undo_) labels.push_back(step.label);
  return labels;
}
std::vector<std::string> UndoStack::RedoLabels() const {
  std::vector<std::string> labels;
  for (auto it = redo_.rbegin(); it != redo_.rend(); ++it) labels.push_back(it->label);
  return labels;
}
size_t UndoStack::NumCommandsInLastStep() const { return undo_.empty() ? 0 : undo_.back().commands.size(); }

void UndoStack::Clear() {
  undo_.clear();
  redo_.clear();
  open_merge_id_ = 0;
}

}  // namespace twinlabel
