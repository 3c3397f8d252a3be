#include "ui/background_jobs.h"

#include <opencv2/imgproc.hpp>
#include <thread>

#include "assets/video_proxy.h"
#include "labelling/track_job.h"

namespace twinlabel::ui {
namespace {

constexpr const char* kTrackJob = "track";
constexpr const char* kProxyJob = "scrub proxy";

void Launch(AppState& app, std::shared_ptr<Job> job, std::function<Status(Job&)> work,
            std::function<void(AppState&)> on_finished) {
  BackgroundJob entry;
  entry.job = job;
  entry.on_finished = std::move(on_finished);
  // The outcome is kept in the job (state and error()), which the panel shows when the thread is done.
  entry.thread = std::make_shared<std::thread>([job, work = std::move(work)] { (void)job->Run(work); });
  app.jobs.push_back(std::move(entry));
}

}  // namespace

bool JobRunning(const AppState& app, const std::string& name) {
  for (const BackgroundJob& j : app.jobs)
    if (j.job->name() == name && !j.job->IsFinished()) return true;
  return false;
}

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
  auto job = std::make_shared<Job>(kTrackJob);
  Launch(
      app, job,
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
      [](AppState& a) {
        if (!a.session) return;
        a.Report(a.session->Reload());
        a.overlay_dirty = true;
        a.Flash("tracking finished: poses re-read");
      });
  app.Flash("tracking started (Jobs tab)");
}

void StartScrubProxyJob(AppState& app) {
  if (!app.session || app.session->video_path().empty()) {
    app.Flash("no video to make a scrub proxy of");
    return;
  }
  if (JobRunning(app, kProxyJob)) return;
  const std::string video = app.session->video_path();
  const std::string proxy = ScrubProxyPath(video);
  auto job = std::make_shared<Job>(kProxyJob);
  Launch(
      app, job,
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
      [](AppState& a) { OpenScrubProxy(a); });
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

void HandleFinishedJobs(AppState& app) {
  for (BackgroundJob& j : app.jobs) {
    if (j.finish_handled || !j.job->IsFinished()) continue;
    j.finish_handled = true;
    if (j.thread && j.thread->joinable()) j.thread->join();
    if (j.job->state() == JobState::kDone && j.on_finished) j.on_finished(app);
    if (j.job->state() == JobState::kFailed) app.Report(Status::Error(j.job->name() + ": " + j.job->error()));
  }
}

}  // namespace twinlabel::ui
