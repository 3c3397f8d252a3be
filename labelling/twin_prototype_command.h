#pragma once
// Storing a twin's registration to the shape prototype (prototype_from_twin) as an undoable edit.
#include <optional>
#include <string>

#include "core/rigid3.h"
#include "labelling/edit_commands.h"

namespace twinlabel {

class TwinPrototypeCommand : public EditCommand {
 public:
  TwinPrototypeCommand(int64_t twin_id, std::optional<Rigid3> prototype_from_twin)
      : twin_id_(twin_id), after_(std::move(prototype_from_twin)) {}
  std::string Label() const override { return after_ ? "Store prototype registration" : "Clear prototype registration"; }
  // The first Apply records what the twin had, for Revert.
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;

 private:
  int64_t twin_id_;
  std::optional<Rigid3> after_;
  std::optional<Rigid3> before_;
  bool captured_ = false;
};

}  // namespace twinlabel
