#pragma once
// The workstation's panels, one per file. Each draws into the current ImGui window/child and edits AppState;
// document edits go through Session (and so through the store and the undo history).
#include <vector>

#include "labelling/project_types.h"
#include "ui/app_state.h"

namespace twinlabel::ui {

// The current frame with the twin overlay; manual alignment gestures and landmark picking (viewport_panel.cpp).
void DrawViewportPanel(AppState& app);
// Scrubber, transport, keyframe markers and provenance coverage (timeline_panel.cpp).
void DrawTimelinePanel(AppState& app);
// tx, ty, tz, rotation and quality against frame over the timeline's visible range (pose_plots_panel.cpp).
void DrawPosePlotsPanel(AppState& app);
// Neighbouring frames with the overlay at their own poses (film_strip_panel.cpp).
void DrawFilmStripPanel(AppState& app);
// One line: frame, time, provenance, quality, fps, messages (status_bar.cpp).
void DrawStatusBar(AppState& app);
// Per-structure colour, opacity, visibility; render mode (structures_panel.cpp).
void DrawStructuresPanel(AppState& app);
// Numeric pose fields, nudges, reset, copy from keyframes, keyframe note/phase (pose_panel.cpp).
void DrawPosePanel(AppState& app);
// Landmark pairs, PnP solve and residuals (landmark_panel.cpp).
void DrawLandmarkPanel(AppState& app);
// Register tab: contour snap, stereo cloud, ICP to it and global registration, shown as the pose preview's ghost
// (registration_panel.cpp, work in registration_preview.h).
void DrawRegistrationPanel(AppState& app);
// Image -> pose network: model, live ghost preview, batch over the sequence with errors on the plots (learned_panel.cpp).
void DrawLearnedPanel(AppState& app);
// Observed contours of the frame: draw (C), pick the structure, select, change, delete; the contour error at the
// working and the preview pose per contour (contour_panel.cpp; the viewport side is ui/contour_view.h).
void DrawContourPanel(AppState& app);
// Anomaly flags as a review queue: go to, accept / fixed / exclude, run the check (review_panel.cpp).
void DrawReviewPanel(AppState& app);
// The open flags of the session's sequence in review order (review_panel.cpp; used by the N shortcut and the
// timeline's flag marks).
std::vector<AnomalyRecord> OpenReviewQueue(const AppState& app);
// Pending keyframe proposals of the sequence as a queue (proposals_panel.cpp): the current one is shown as the pose
// preview's cyan ghost over its frame; accept (Enter), reject (X), next / previous (P / Shift+P); adjust the pose
// with the usual editing first and Accept stores the adjusted pose (provenance manual). The edits are those of
// `twinlabel proposals` (labelling/proposal_commands.h), one undo step each.
void DrawProposalsPanel(AppState& app);
// The shortcuts' side of it: step to the next (previous) pending proposal and show it (opens the tab); accept or
// reject the one shown. Each reports failures through app and returns whether it acted.
bool StepProposal(AppState& app, bool forward);
bool AcceptShownProposal(AppState& app);
bool RejectShownProposal(AppState& app);
// The undo history as a list; clicking a step undoes or redoes up to it (history_panel.cpp).
void DrawHistoryPanel(AppState& app);
// Background jobs with progress and cancel (jobs_panel.cpp).
void DrawJobsPanel(AppState& app);
// The Jobs tab's form that trains a pose network on the open project in the background (train_panel.cpp).
void DrawTrainSection(AppState& app);
// Project: open/create, recent projects, add sequence, relink missing files (project_panel.cpp).
void DrawProjectPanel(AppState& app);
// The '?' overlay with the shortcuts (help_overlay.cpp).
void DrawHelpOverlay(AppState& app);
// Help > Workflow guide: calibrate, twin, keyframes, track, review, export (workflow_guide.cpp).
void DrawWorkflowGuide(AppState& app);
// Help > About: the program's and its libraries' versions (about_window.cpp).
void DrawAboutWindow(AppState& app);
// Help > Colour legend: provenance, keyframe, gap, flag and scrubber colours of the timeline (legend_window.cpp).
void DrawLegendWindow(AppState& app);
// Ctrl+G: a field for a frame index or a time (goto_frame_window.cpp).
void DrawGotoFrameWindow(AppState& app);
// Global keyboard shortcuts, handled once per frame when no text field has focus (shortcuts.cpp).
void HandleShortcuts(AppState& app);

// Opens a project into app (replacing the current one); failures are shown and keep the session alive
// (workstation.cpp).
void OpenProject(AppState& app, const std::string& path);
// Called after the session, its twin or its video changed: refreshes styles, renderer mesh and decoder.
void OnSessionChanged(AppState& app);
// Formats seconds as m:ss.mmm.
std::string FormatTime(double seconds);
// "12 / 299": a 0-based frame index and the last index of a sequence of frame_count frames (the numbering of the
// timeline, the status bar and the pose-track JSON).
std::string FormatFrameOf(int64_t frame, int64_t frame_count);
// Moves to a frame and asks the decoder for it.
void GoToFrame(AppState& app, int64_t frame);

}  // namespace twinlabel::ui
