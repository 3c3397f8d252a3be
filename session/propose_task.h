#pragma once
// `twinlabel propose` as a background task of the workstation (Review > Proposals): the same headless code
// (labelling/proposal_job.h: frame selection, the proposal chain, pending proposals stored in one transaction)
// run through the task manager on its own connection to the project, with progress (frames) and cancel.
#include <cstdint>
#include <string>

#include "labelling/proposal_job.h"
#include "session/task_manager.h"

namespace twinlabel {

inline constexpr const char* kProposeTask = "propose";

// Proposes the frames of `selection` in sequence `sequence_id` of the project at `project_path` as the task
// "propose"; its status text says what was proposed by grade, and which frames failed. Refused, saying why, when a
// propose task is running already or the selection is empty.
StatusOr<TaskHandle> StartProposeTask(TaskManager& tasks, const std::string& project_path, int64_t sequence_id,
                                      const ProposalFrameSelection& selection, const ProposeOptions& options,
                                      TaskManager::FollowUp on_done = {});

}  // namespace twinlabel
