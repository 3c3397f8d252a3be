#pragma once
// The workstation's headless state for one window: the open session, the proposal shown beside the working pose,
// the series the pose plots draw besides the poses, the Learned tab's state, the background tasks and the
// messages. ui's AppState extends it with what is drawn (textures, view, layout); tests and the CLI use it as it is.
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "session/pose_preview.h"
#include "session/session.h"
#include "session/task_manager.h"

namespace twinlabel {

// A series drawn under the pose plots besides the poses themselves (e.g. a registration's error against the
// labels), for one sequence; points are (frame, value), in frame order. color: 0xAABBGGRR (ImGui's IM_COL32).
struct ExtraPlotSeries {
  std::string name;
  std::string owner;  // who made it ("learned"), to replace or clear its own
  uint32_t color = 0xffffffff;
  int64_t sequence_id = 0;
  std::vector<std::pair<int64_t, double>> points;
};

struct LearnedState;  // session/learned_preview.h

// Lives on one thread (the UI's); background work reaches it only through task follow-ups.
struct Workspace {
  std::unique_ptr<Session> session;
  // A registration's proposed pose, drawn as a ghost beside the working pose (session/pose_preview.h).
  PosePreview preview;
  std::vector<ExtraPlotSeries> extra_plots;
  std::shared_ptr<LearnedState> learned;  // the Learned tab (session/learned_preview.h)
  // The poses or the twin changed under the view (a task re-read them): the owner redraws the overlay.
  bool overlay_dirty = true;

  // Messages: a short-lived flash line and a log of errors; now_s is the owner's clock (seconds).
  std::string flash;
  double flash_until_s = 0;
  std::deque<std::string> log;
  double now_s = 0;

  // Background work (Jobs tab). Last: destroyed first, so that its tasks are cancelled and joined before the rest.
  TaskManager tasks;

  void Flash(const std::string& text, double seconds = 2.5) {
    flash = text;
    flash_until_s = now_s + seconds;
  }
  // Shows a failure (flash line and log); returns whether the status was ok.
  bool Report(const Status& status) {
    if (status.ok()) return true;
    Flash(status.message(), 5.0);
    log.push_back(status.message());
    while (log.size() > 200) log.pop_front();
    return false;
  }
  // Runs the follow-ups of tasks that finished since the last call and reports the failed ones (the workstation
  // calls it once per frame).
  void HandleFinishedTasks();
};

}  // namespace twinlabel
