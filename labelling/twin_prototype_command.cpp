#include "labelling/twin_prototype_command.h"

#include "labelling/project_store.h"

namespace twinlabel {

Status TwinPrototypeCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    StatusOr<TwinRecord> twin = store.GetTwin(twin_id_);
    if (!twin.ok()) return twin.status();
    before_ = twin->prototype_from_twin;
  }
  Status s = store.SetTwinPrototype(twin_id_, after_);
  if (s.ok()) captured_ = true;
  return s;
}

Status TwinPrototypeCommand::Revert(ProjectStore& store) { return store.SetTwinPrototype(twin_id_, before_); }

}  // namespace twinlabel
