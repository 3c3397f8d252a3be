#include "ui/background_jobs.h"

#include <opencv2/imgproc.hpp>
#include <memory>
#include <thread>

#include "assets/video_proxy.h"
#include "labelling/track_job.h"
#include "session/propose_task.h"

namespace twinlabel::ui {
namespace {

constexpr const char* kTrackJob = "track";
constexpr const char* kProxyJob = "scrub proxy";

}  // namespace

bool JobRunning(const AppState& app, const std::string& name) { return app.tasks.Running(name); }

void StartTrackJob(AppState& app, bool force) {
  if (!app.session) return;
  if (JobRunning(app, kTrackJob)) {
    app.Flash("tracking is already running (Jobs tab)");
    return;
  }
  if (app.session->editing()) app.Report(app.session->EndPoseEdit("align twin"));
  const std::string project = app.session->store().path();
  TrackJobOptions options;
  const SequenceRecord& seq = app.session->sequence();
  options.sequence = seq.name.empty() ? std::to_string(seq.id) : seq.name;
  options.threads = std::max(1u, std::thread::hardware_concurrency());
  options.force = force;
  app.tasks.Launch(
      kTrackJob,
      [project, options](Job& j) -> Status {
        // Its own connection: the UI keeps working on the project (SQLite serialises the writes).
        auto store = ProjectStore::Open(project);
        if (!store.ok()) return store.status();
        auto result = RunTrackJob(**store, options, &j);
        if (!result.ok()) return result.status();
        j.SetStatusText(std::to_string(result->frames_written) + " frames written, " +
                        std::to_string(result->tasks_failed) + " task(s) failed, " +
                        std::to_string(result->tasks_skipped) + " up to date");
        return Status::Ok();
      },
      [&app] {
        if (!app.session) return;
        app.Report(app.session->Reload());
        app.overlay_dirty = true;
        app.Flash("tracking finished: poses re-read");
      });
  app.Flash("tracking started (Jobs tab)");
}

void StartProposeJob(AppState& app, const ProposalFrameSelection& selection, const ProposeOptions& options) {
  if (!app.session) return;
  if (app.session->editing()) app.Report(app.session->EndPoseEdit("align twin"));
  auto job = std::make_shared<std::shared_ptr<Job>>();  // set below, read by the follow-up on the UI thread
  auto task = StartProposeTask(app.tasks, app.session->store().path(), app.session->sequence().id, selection, options,
                               [&app, job] {
                                 if (!app.session) return;
                                 app.Report(app.session->Reload());
                                 app.Flash("proposing finished: " + (*job ? (*job)->status_text() : std::string()) +
                                           "; Review > Proposals (P steps through them)", 6.0);
                               });
  if (!app.Report(task.status())) return;
  *job = task->job;
  app.Flash("proposing started (Jobs tab)");
}

void StartScrubProxyJob(AppState& app) {
  if (!app.session || app.session->video_path().empty()) {
    app.Flash("no video to make a scrub proxy of");
    return;
  }
  if (JobRunning(app, kProxyJob)) return;
  const std::string video = app.session->video_path();
  const std::string proxy = ScrubProxyPath(video);
  app.tasks.Launch(
      kProxyJob,
      [video, proxy](Job& j) -> Status {
        ScrubProxyOptions options;
        options.job = &j;
        auto result = BuildScrubProxy(video, proxy, options);
        if (!result.ok()) return result.status();
        if (result->cancelled) return Status::Ok();  // Job::Run marks it cancelled
        j.SetProgress(1.0);
        j.SetStatusText(std::to_string(result->frames_written) + " frames at " + std::to_string(result->width) +
                        "x" + std::to_string(result->height));
        return Status::Ok();
      },
      [&app] { OpenScrubProxy(app); });
}

void OpenScrubProxy(AppState& app) {
  app.proxy_fetcher.reset();
  app.proxy.reset();
  app.proxy_requested = -1;
  if (!app.session || !app.session->video() || app.session->video_path().empty()) return;
  const std::string video_path = app.session->video_path();
  const std::string proxy_path = ScrubProxyPath(video_path);
  if (!ScrubProxyIsCurrent(video_path, proxy_path)) return;
  VideoOpenOptions options;
  options.cache_bytes = size_t(64) << 20;
  auto proxy = VideoSource::Open(proxy_path, options);
  const VideoInfo& info = app.session->video()->info();
  if (!proxy.ok() || (*proxy)->info().frame_count != info.frame_count) return;  // stale or broken: not used
  app.proxy = std::shared_ptr<VideoSource>(std::move(proxy).value());
  std::shared_ptr<VideoSource> source = app.proxy;
  const int w = info.width, h = info.height;
  // Shown in place of the full frame: scaled up to the video's size (undistortion is skipped while scrubbing).
  app.proxy_fetcher = std::make_unique<FrameFetcher>([source, w, h](int64_t index) -> StatusOr<cv::Mat> {
    StatusOr<cv::Mat> frame = source->Frame(index);
    if (!frame.ok()) return frame;
    cv::Mat full;
    cv::resize(*frame, full, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    return full;
  });
}



}  // namespace twinlabel::ui
