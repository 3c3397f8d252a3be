#pragma once
// Undoable edits of observed contours (labelling/observed_contour.h), for the UndoStack: add, edit (structure,
// points, closed flag) and delete. Each Apply/Revert is one store call (one transaction with its audit row).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "labelling/edit_commands.h"
#include "labelling/observed_contour.h"

namespace twinlabel {

// One contour before and after the edit (nullopt = absent). The first Apply captures the stored state; a deleted
// contour comes back with its id, author and creation time on undo.
class ObservedContourCommand : public EditCommand {
 public:
  enum class Kind { kAdd, kEdit, kDelete };
  // kAdd: `contour` is the new contour (its id is ignored). kEdit: `contour.id` names the contour and its
  // structure/points/closed are the new state. kDelete: only `contour.id` counts.
  ObservedContourCommand(Kind kind, ObservedContour contour);

  std::string Label() const override;
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;
  // Consecutive edits of the same contour (dragging a point) fold into one.
  bool MergeWith(const EditCommand& next) override;

  // The contour's id once applied (for kAdd: the id the store gave it; 0 before).
  int64_t contour_id() const { return id_; }
  const std::optional<ObservedContour>& before() const { return before_; }
  const std::optional<ObservedContour>& after() const { return after_; }

 private:
  // Makes the store hold `state` for this contour, from `current` (what it holds now).
  Status Write(ProjectStore& store, const std::optional<ObservedContour>& current,
               const std::optional<ObservedContour>& state, const std::string& action);
  std::string ActionName() const;

  Kind kind_;
  ObservedContour request_;
  int64_t id_ = 0;
  bool captured_ = false;
  bool applied_once_ = false;
  std::optional<ObservedContour> before_;
  std::optional<ObservedContour> after_;
};

std::unique_ptr<ObservedContourCommand> MakeAddContour(const ObservedContour& contour);
std::unique_ptr<ObservedContourCommand> MakeEditContour(const ObservedContour& contour);
std::unique_ptr<ObservedContourCommand> MakeDeleteContour(int64_t contour_id);

}  // namespace twinlabel
