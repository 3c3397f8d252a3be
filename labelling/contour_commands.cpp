#include "labelling/contour_commands.h"

#include <utility>

namespace twinlabel {

ObservedContourCommand::ObservedContourCommand(Kind kind, ObservedContour contour)
    : kind_(kind), request_(std::move(contour)), id_(kind == Kind::kAdd ? 0 : request_.id) {}

std::string ObservedContourCommand::ActionName() const {
  switch (kind_) {
    case Kind::kAdd: return "add_contour";
    case Kind::kEdit: return "edit_contour";
    case Kind::kDelete: return "delete_contour";
  }
  return "contour";
}

std::string ObservedContourCommand::Label() const {
  const std::string what = kind_ == Kind::kAdd ? "Add" : kind_ == Kind::kEdit ? "Edit" : "Delete";
  const std::optional<ObservedContour>& c = after_ ? after_ : before_;
  if (c) return what + " contour of " + c->structure + " on frame " + std::to_string(c->frame);
  if (kind_ == Kind::kAdd) return what + " contour of " + request_.structure + " on frame " + std::to_string(request_.frame);
  return what + " contour " + std::to_string(id_);
}

Status ObservedContourCommand::Write(ProjectStore& store, const std::optional<ObservedContour>& current,
                                     const std::optional<ObservedContour>& state, const std::string& action) {
  if (!state) return current ? store.DeleteObservedContour(current->id, action) : Status::Ok();
  if (current) return store.UpdateObservedContour(*state, action);
  StatusOr<int64_t> id = store.AddObservedContour(*state, action);
  if (!id.ok()) return id.status();
  id_ = *id;
  return Status::Ok();
}

Status ObservedContourCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    std::optional<ObservedContour> current;
    if (kind_ != Kind::kAdd) {
      StatusOr<std::optional<ObservedContour>> stored = store.GetObservedContour(id_);
      if (!stored.ok()) return stored.status();
      if (!stored->has_value()) return Status::Error("there is no contour " + std::to_string(id_));
      current = **stored;
    }
    std::optional<ObservedContour> next;
    if (kind_ == Kind::kAdd) {
      next = request_;
      next->id = 0;
    } else if (kind_ == Kind::kEdit) {
      next = *current;
      next->structure = request_.structure;
      next->points_px = request_.points_px;
      next->closed = request_.closed;
    }
    // First write: an add gets its id from the store, which the redo then reuses.
    if (Status s = Write(store, current, next, ActionName()); !s.ok()) return s;
    before_ = current;
    after_ = next;
    if (after_ && kind_ == Kind::kAdd) {
      StatusOr<std::optional<ObservedContour>> stored = store.GetObservedContour(id_);
      if (stored.ok() && stored->has_value()) after_ = **stored;  // with its id, author and time
    }
    captured_ = true;
    applied_once_ = true;
    return Status::Ok();
  }
  return Write(store, before_, after_, "redo:" + ActionName());
}

Status ObservedContourCommand::Revert(ProjectStore& store) {
  if (!captured_) return Status::Error("cannot undo an edit that was never applied");
  return Write(store, after_, before_, "undo:" + ActionName());
}

bool ObservedContourCommand::MergeWith(const EditCommand& next) {
  const auto* other = dynamic_cast<const ObservedContourCommand*>(&next);
  if (!other || !other->captured_ || !captured_) return false;
  if (kind_ != Kind::kEdit || other->kind_ != Kind::kEdit || other->id_ != id_) return false;
  after_ = other->after_;
  return true;
}

std::unique_ptr<ObservedContourCommand> MakeAddContour(const ObservedContour& contour) {
  return std::make_unique<ObservedContourCommand>(ObservedContourCommand::Kind::kAdd, contour);
}

std::unique_ptr<ObservedContourCommand> MakeEditContour(const ObservedContour& contour) {
  return std::make_unique<ObservedContourCommand>(ObservedContourCommand::Kind::kEdit, contour);
}

std::unique_ptr<ObservedContourCommand> MakeDeleteContour(int64_t contour_id) {
  ObservedContour c;
  c.id = contour_id;
  return std::make_unique<ObservedContourCommand>(ObservedContourCommand::Kind::kDelete, c);
}

}  // namespace twinlabel
