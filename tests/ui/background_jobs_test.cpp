#include "ui/background_jobs.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "assets/video_proxy.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel::ui {
namespace {

// Waits (bounded) until every task of the app finished, then runs their follow-ups as the UI loop would.
void FinishJobs(AppState& app) {
  for (const TaskInfo& t : app.tasks.List()) EXPECT_TRUE(app.tasks.Wait(t.id, std::chrono::minutes(3))) << t.name;
  app.HandleFinishedTasks();
}

// A synthetic project with keyframes only, opened into a window-less AppState as the workstation would.
void OpenSynthApp(AppState& app, testing::SynthProject& p) {
  const std::string path = p.store->path();
  p.store.reset();
  auto session = Session::Open(path);
  ASSERT_TRUE(session.ok()) << session.status().message();
  app.session = std::move(session).value();
}

TEST(BackgroundJobs, TrackJobFillsTheSessionWithAccuratePoses) {
  // Keyframes only (0, 20, 40): the GUI's track job must write every frame between them through its own
  // connection, and the session must show them once the job finished.
  testing::SynthProject p = testing::MakeSynthProject("ui_track_job", 41, 320, 256, 20, /*keyframes_only=*/true);
  AppState app;
  ASSERT_NO_FATAL_FAILURE(OpenSynthApp(app, p));
  ASSERT_TRUE(app.session->frame_poses().empty());
  StartTrackJob(app, /*force=*/false);
  ASSERT_EQ(app.tasks.List().size(), 1u);
  EXPECT_TRUE(JobRunning(app, "track"));
  StartTrackJob(app, false);  // refused while one runs
  EXPECT_EQ(app.tasks.List().size(), 1u);
  FinishJobs(app);
  const TaskInfo track = app.tasks.List().at(0);
  ASSERT_EQ(track.state, JobState::kDone) << track.message;
  EXPECT_TRUE(track.finish_handled);
  const auto& poses = app.session->frame_poses();
  EXPECT_GE(poses.size(), 38u);  // frames 1-19 and 21-39 at least
  double worst_mm = 0;
  for (const PoseTrackFrame& gt : p.gt.frames) {
    auto it = poses.find(gt.index);
    if (it == poses.end()) continue;
    worst_mm = std::max(worst_mm, (it->second.cam_from_twin.translation - gt.cam_from_twin.translation).norm());
  }
  EXPECT_LT(worst_mm, 5.0);
  EXPECT_EQ(app.log.size(), 0u);
}

TEST(BackgroundJobs, ScrubProxyJobBuildsAndOpensTheProxy) {
  testing::SynthProject p = testing::MakeSynthProject("ui_proxy_job", 12, 320, 256, 6, /*keyframes_only=*/true);
  AppState app;
  ASSERT_NO_FATAL_FAILURE(OpenSynthApp(app, p));
  ASSERT_FALSE(app.session->video_path().empty());
  std::filesystem::remove(ScrubProxyPath(app.session->video_path()));
  OpenScrubProxy(app);
  EXPECT_EQ(app.proxy, nullptr);  // none yet
  StartScrubProxyJob(app);
  FinishJobs(app);
  const TaskInfo proxy = app.tasks.List().at(0);
  ASSERT_EQ(proxy.state, JobState::kDone) << proxy.message;
  EXPECT_DOUBLE_EQ(proxy.progress, 1.0);
  ASSERT_NE(app.proxy, nullptr);
  EXPECT_EQ(app.proxy->info().frame_count, 12);
  ASSERT_NE(app.proxy_fetcher, nullptr);
  // The fetcher gives proxy frames at the video's size (shown in its place).
  app.proxy_fetcher->Request(7);
  std::optional<FetchedFrame> got;
  for (int i = 0; i < 500 && !got; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    got = app.proxy_fetcher->Poll();
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_TRUE(got->error.empty()) << got->error;
  EXPECT_EQ(got->index, 7);
  EXPECT_EQ(got->image.cols, 320);
  EXPECT_EQ(got->image.rows, 256);
}

}  // namespace
}  // namespace twinlabel::ui
