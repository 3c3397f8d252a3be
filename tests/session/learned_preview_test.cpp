// The Learned tab's logic without a window (session/learned_preview.h): the latest-wins worker drops stale requests, the
// live preview shows the shipped model's pose of the current frame through the pose preview, and the batch job's
// per-frame errors equal those against the synthetic ground truth, go to the plots, and are stored only on request.
#include "session/learned_preview.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

const std::string kModel = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.onnx";

template <typename Pred>
bool WaitFor(Pred pred, std::chrono::milliseconds limit = std::chrono::seconds(60)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(LatestWinsWorker, RequestsMadeWhileBusyReplaceEachOther) {
  std::atomic<bool> release{false};
  std::atomic<int> started{0};
  LatestWinsWorker<int64_t> worker([&](int64_t key) {
    ++started;
    while (!release.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return key * 10;
  });
  worker.Request(1);
  ASSERT_TRUE(WaitFor([&] { return started.load() == 1; }));  // busy with 1
  worker.Request(2);
  worker.Request(3);
  const uint64_t last = worker.Request(4);
  EXPECT_EQ(worker.dropped(), 2u);  // 2 and 3 never ran
  EXPECT_TRUE(worker.Busy());
  release = true;
  std::vector<int64_t> seen;
  ASSERT_TRUE(WaitFor([&] {
    if (auto d = worker.Poll()) {
      seen.push_back(d->key);
      EXPECT_EQ(d->result, d->key * 10);
      if (d->key == 4) EXPECT_EQ(d->request_id, last);
    }
    return !seen.empty() && seen.back() == 4;
  }));
  for (int64_t k : seen) EXPECT_TRUE(k == 1 || k == 4) << k;
  EXPECT_EQ(worker.completed(), 2u);
  EXPECT_EQ(started.load(), 2);
  EXPECT_FALSE(worker.Busy());
}

// A synthetic project (GT keyframes every 10 frames, GT fused poses elsewhere) opened into a workspace.
struct LearnedFixture {
  testing::SynthProject project;
  Workspace app;
  explicit LearnedFixture(const std::string& name, int frames = 30)
      : project(testing::MakeSynthProject(name, frames, 192, 160, 10)) {
    const std::string path = project.store->path();
    project.store.reset();
    auto session = Session::Open(path);
    if (!session.ok()) throw std::runtime_error(session.status().message());
    app.session = std::move(session).value();
  }
  const Rigid3& Gt(int64_t frame) const { return project.gt.frames.at(static_cast<size_t>(frame)).cam_from_twin; }
};

void FinishJobs(Workspace& app) {
  for (const TaskInfo& t : app.tasks.List()) ASSERT_TRUE(app.tasks.Wait(t.id, std::chrono::minutes(3))) << t.name;
  app.HandleFinishedTasks();
}

TEST(LearnedPreview, LiveShowsTheNetworksPoseOfTheCurrentFrame) {
  LearnedFixture fx("ui_learned_live");
  Workspace& app = fx.app;
  ASSERT_TRUE(LoadLearnedModel(app, kModel).ok());
  EXPECT_FALSE(LoadLearnedModel(app, kModel + ".missing").ok());  // a bad file keeps the loaded model
  ASSERT_NE(Learned(app).network, nullptr);
  app.session->SetFrame(5);
  Learned(app).live = true;
  ASSERT_TRUE(WaitFor([&] {
    PumpLearnedPreview(app);
    return app.preview.active;
  }));
  EXPECT_EQ(app.preview.frame, 5);
  EXPECT_EQ(app.preview.owner, "learned");
  EXPECT_EQ(app.preview.provenance, PoseSource::kRegisteredLearned);
  EXPECT_TRUE(PosePreviewApplies(app.preview, *app.session));
  EXPECT_NE(app.preview.figures.find("vertex"), std::string::npos) << app.preview.figures;  // frame 5 has a label
  const PatientTwin& twin = *app.session->twin();
  EXPECT_LT(MeanVertexDistanceMm(twin, app.preview.cam_from_twin, fx.Gt(5)), 25.0);
  ASSERT_TRUE(Learned(app).last.has_value());
  EXPECT_GT(Learned(app).last->ms, 0.0);
  {
    // The out-of-range flag is the one `register learned` (the batch) reports for the same frame.
    auto network = PoseNetwork::Load(kModel);
    ASSERT_TRUE(network.ok()) << network.status().message();
    auto batch = RunPoseNetworkBatch(*network, *app.session->video(), app.session->camera(), twin, {5}, {});
    ASSERT_TRUE(batch.ok()) << batch.status().message();
    ASSERT_EQ(batch->frames.size(), 1u);
    const TrainingRangeCheck& live = Learned(app).last->range;
    EXPECT_EQ(live.distribution_known, batch->frames[0].range.distribution_known);
    EXPECT_EQ(live.outside, batch->frames[0].range.outside);
    EXPECT_EQ(live.reasons, batch->frames[0].range.reasons);
    EXPECT_EQ(live.outside, app.preview.figures.find("outside the model's training data") != std::string::npos);
  }
  EXPECT_GE(Learned(app).last_latency_ms, Learned(app).last->ms);

  // Moving on: the preview follows to the new frame.
  app.session->SetFrame(17);
  ASSERT_TRUE(WaitFor([&] {
    PumpLearnedPreview(app);
    return app.preview.active && app.preview.frame == 17;
  }));
  EXPECT_LT(MeanVertexDistanceMm(twin, app.preview.cam_from_twin, fx.Gt(17)), 25.0);

  // Another registration's preview of the current frame is not replaced.
  app.session->SetFrame(18);
  ShowPosePreview(app.preview, *app.session, fx.Gt(18), "icp", PoseSource::kRegisteredIcp);
  const uint64_t before = Learned(app).previews_shown;
  ASSERT_TRUE(WaitFor([&] {
    PumpLearnedPreview(app);
    return Learned(app).last_frame == 18;
  }));
  EXPECT_EQ(app.preview.owner, "icp");
  EXPECT_EQ(Learned(app).previews_shown, before);

  // Live off: the learned preview goes, and so does the worker.
  app.session->SetFrame(19);
  ASSERT_TRUE(WaitFor([&] {
    PumpLearnedPreview(app);
    return app.preview.active && app.preview.owner == "learned";
  }));
  Learned(app).live = false;
  PumpLearnedPreview(app);
  EXPECT_FALSE(app.preview.active);
  EXPECT_EQ(Learned(app).worker, nullptr);
}

TEST(LearnedPreview, BatchErrorsMatchTheGroundTruthAndGoToThePlots) {
  LearnedFixture fx("ui_learned_batch");
  Workspace& app = fx.app;
  ASSERT_TRUE(LoadLearnedModel(app, kModel).ok());
  StartLearnedBatchJob(app, {/*stride=*/2, /*write=*/false});
  ASSERT_EQ(app.tasks.List().size(), 1u);
  StartLearnedBatchJob(app, {2, false});  // refused while one runs
  EXPECT_EQ(app.tasks.List().size(), 1u);
  ASSERT_NO_FATAL_FAILURE(FinishJobs(app));
  ASSERT_EQ(app.tasks.List()[0].state, JobState::kDone) << app.tasks.List()[0].message;
  ASSERT_NE(Learned(app).batch, nullptr);
  const LearnedBatchResult& b = *Learned(app).batch;
  ASSERT_EQ(b.frames.size(), 15u);  // 0, 2, ..., 28
  const PatientTwin& twin = *app.session->twin();
  double sum_vertex = 0;
  for (size_t i = 0; i < b.frames.size(); ++i) {
    const LearnedFrameResult& f = b.frames[i];
    EXPECT_EQ(f.frame, static_cast<int64_t>(2 * i));
    ASSERT_TRUE(f.error.has_value()) << f.frame;  // every frame is labelled (GT keyframes and GT fused poses)
    // The labels are the ground truth, so the errors are those against it.
    const PoseError gt = ComparePoses(twin, f.cam_from_twin, fx.Gt(f.frame));
    EXPECT_NEAR(f.error->translation_mm, gt.translation_mm, 1e-6);
    EXPECT_NEAR(f.error->rotation_deg, gt.rotation_deg, 1e-6);
    EXPECT_NEAR(f.error->vertex_mm, gt.vertex_mm, 1e-6);
    EXPECT_EQ(f.label_source, f.frame % 10 == 0 ? "imported" : "fused") << f.frame;
    sum_vertex += gt.vertex_mm;
  }
  int64_t labelled = 0;
  EXPECT_NEAR(b.MeanError(&labelled).vertex_mm, sum_vertex / 15.0, 1e-9);
  EXPECT_EQ(labelled, 15);
  EXPECT_LT(b.MeanError().vertex_mm, 25.0);
  EXPECT_GT(b.FramesPerSecond(), 0.0);
  // Plots: translation and rotation error series of this sequence.
  ASSERT_EQ(app.extra_plots.size(), 2u);
  for (const ExtraPlotSeries& s : app.extra_plots) {
    EXPECT_EQ(s.sequence_id, app.session->sequence().id);
    ASSERT_EQ(s.points.size(), 15u);
  }
  EXPECT_NEAR(app.extra_plots[0].points[3].second, b.frames[3].error->translation_mm, 1e-12);
  EXPECT_NEAR(app.extra_plots[1].points[3].second, b.frames[3].error->rotation_deg, 1e-12);
  // Not asked to store: the project has no learned poses.
  for (const auto& [f, p] : app.session->frame_poses()) EXPECT_NE(p.source, PoseSource::kRegisteredLearned);

  // Asked to store: every third frame's stored pose becomes the prediction; keyframes stay; plots are replaced.
  StartLearnedBatchJob(app, {3, true});
  ASSERT_NO_FATAL_FAILURE(FinishJobs(app));
  ASSERT_EQ(app.tasks.List().back().state, JobState::kDone) << app.tasks.List().back().message;
  const LearnedBatchResult& w = *Learned(app).batch;
  ASSERT_EQ(w.frames.size(), 10u);
  EXPECT_EQ(app.extra_plots.size(), 2u);
  for (const LearnedFrameResult& f : w.frames) {
    auto it = app.session->frame_poses().find(f.frame);
    ASSERT_NE(it, app.session->frame_poses().end()) << f.frame;
    EXPECT_EQ(it->second.source, PoseSource::kRegisteredLearned) << f.frame;
    EXPECT_TRUE(it->second.cam_from_twin.IsApprox(f.cam_from_twin, 1e-9, 1e-6)) << f.frame;
  }
  EXPECT_EQ(app.session->keyframes().size(), 3u);
  EXPECT_EQ(app.session->keyframes().at(0).source, PoseSource::kImported);
  // The labels now leave the learned poses out (a prediction is never compared with itself).
  const auto labels = SessionLabels(*app.session);
  EXPECT_EQ(labels.count(3), 0u);
  EXPECT_EQ(labels.count(4), 1u);
  EXPECT_EQ(labels.count(0), 1u);
}

TEST(LearnedPreview, ACancelledBatchStoresNothing) {
  LearnedFixture fx("ui_learned_cancel", 60);
  Workspace& app = fx.app;
  ASSERT_TRUE(LoadLearnedModel(app, kModel).ok());
  StartLearnedBatchJob(app, {1, true});
  ASSERT_EQ(app.tasks.List().size(), 1u);
  EXPECT_TRUE(app.tasks.Cancel(app.tasks.List()[0].id));
  ASSERT_NO_FATAL_FAILURE(FinishJobs(app));
  EXPECT_EQ(app.tasks.List()[0].state, JobState::kCancelled);
  EXPECT_EQ(Learned(app).batch, nullptr);
  EXPECT_TRUE(app.extra_plots.empty());
  ASSERT_TRUE(app.session->Reload().ok());
  for (const auto& [f, p] : app.session->frame_poses()) EXPECT_NE(p.source, PoseSource::kRegisteredLearned);
}

TEST(LearnedPreview, BatchWithoutAModelIsRefused) {
  LearnedFixture fx("ui_learned_nomodel", 4);
  StartLearnedBatchJob(fx.app, {1, false});
  EXPECT_TRUE(fx.app.tasks.List().empty());
  EXPECT_NE(fx.app.flash.find("model"), std::string::npos) << fx.app.flash;
}

}  // namespace
}  // namespace twinlabel
