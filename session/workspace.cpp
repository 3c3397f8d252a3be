#include "session/workspace.h"

namespace twinlabel {

void Workspace::HandleFinishedTasks() {
  for (const TaskInfo& t : tasks.RunFollowUps())
    if (t.state == JobState::kFailed) Report(Status::Error(t.name + ": " + t.message));
}

}  // namespace twinlabel
