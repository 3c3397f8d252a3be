#pragma once
// Work the workstation starts in the background through its task manager (session/task_manager.h), listed in the
// Jobs tab with progress and cancel: tracking the sequence (labelling/track_job.h, through its own connection to
// the project file) and building the scrub proxy. When a task is done, its follow-up (re-reading poses, opening
// the proxy) runs on the UI thread.
#include "labelling/proposal_job.h"
#include "ui/app_state.h"

namespace twinlabel::ui {

// Tracks every keyframe interval of the session's sequence that is out of date (all when force). Refused while
// another track job of this window runs.
void StartTrackJob(AppState& app, bool force);
// Proposes keyframes on the session's sequence (session/propose_task.h: the code of `twinlabel propose`, with
// `options` as its flags: a model_path adds the pose network's starts); when done the session re-reads the project
// and the Proposals tab shows the pending ones.
void StartProposeJob(AppState& app, const ProposalFrameSelection& selection, const ProposeOptions& options = {});
// Builds the scrub proxy of the session's video into the user's cache folder.
void StartScrubProxyJob(AppState& app);
// Opens the session video's proxy when one exists and matches it (called when the session or video changed).
void OpenScrubProxy(AppState& app);
// True while a job of this name is queued or running.
bool JobRunning(const AppState& app, const std::string& name);

}  // namespace twinlabel::ui
