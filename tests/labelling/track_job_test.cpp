#include "labelling/track_job.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "assets/calibration_io.h"
#include "assets/twin_io.h"
#include "assets/video_writer.h"
#include "labelling/anomaly_check.h"
#include "labelling/project_setup.h"
#include "labelling/review_commands.h"
#include "labelling/undo_stack.h"
#include "tests/tracking/tracking_scene.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// One rendered scene written as a real H.264 video, calibration and twin, shared by the tests of this binary.
class TrackJobTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("twinlabel_track_job_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    testing::TrackingSceneOptions o;
    o.frames = 181;
    o.seed = 21;
    scene_ = new testing::TrackingScene(testing::MakeTrackingScene(o));
    VideoWriterOptions vo;
    vo.fps = 60.0;
    vo.gop = 30;
    vo.crf = 10;
    auto writer = VideoWriter::Open((*dir_ / "video.mp4").string(), o.width, o.height, vo);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (const cv::Mat& grey : scene_->frames) {
      cv::Mat bgr;
      cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
      ASSERT_TRUE((*writer)->Write(bgr).ok());
    }
    ASSERT_TRUE((*writer)->Close().ok());
    Calibration calibration;
    calibration.left = scene_->camera;
    ASSERT_TRUE(SaveCalibration((*dir_ / "calib.yaml").string(), calibration).ok());
    auto twin_path = SaveTwin((*dir_ / "twin").string(), scene_->twin);
    ASSERT_TRUE(twin_path.ok()) << twin_path.status().message();
    twin_path_ = new std::string(*twin_path);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete scene_;
    delete twin_path_;
  }

  // A fresh project on the shared files with keyframes (ground-truth poses) at `keys`.
  std::unique_ptr<ProjectStore> MakeProject(const std::string& name, const std::vector<int64_t>& keys) {
    const fs::path path = *dir_ / (name + ".twinlabel");
    fs::remove(path);
    auto store = ProjectStore::Create(path.string());
    EXPECT_TRUE(store.ok()) << store.status().message();
    AddSequenceOptions add;
    add.video_path = (*dir_ / "video.mp4").string();
    add.calibration_path = (*dir_ / "calib.yaml").string();
    add.twin_path = *twin_path_;
    auto added = AddSequenceFromFiles(**store, add);
    EXPECT_TRUE(added.ok()) << added.status().message();
    sequence_id_ = added->sequence.id;
    for (int64_t k : keys) PutKey(**store, k, scene_->gt[static_cast<size_t>(k)]);
    return std::move(*store);
  }

  void PutKey(ProjectStore& store, int64_t frame, const Rigid3& pose) {
    KeyframeRecord key;
    key.sequence_id = sequence_id_;
    key.frame = frame;
    key.cam_from_twin = pose;
    ASSERT_TRUE(store.PutKeyframe(key).ok());
  }

  double MeanVertexError(const std::vector<FramePose>& poses) {
    double sum = 0;
    for (const FramePose& p : poses)
      sum += testing::VertexError(scene_->twin, p.cam_from_twin, scene_->gt[static_cast<size_t>(p.frame)])[0];
    return poses.empty() ? 0.0 : sum / static_cast<double>(poses.size());
  }

  static fs::path* dir_;
  static testing::TrackingScene* scene_;
  static std::string* twin_path_;
  int64_t sequence_id_ = 0;
};

fs::path* TrackJobTest::dir_ = nullptr;
testing::TrackingScene* TrackJobTest::scene_ = nullptr;
std::string* TrackJobTest::twin_path_ = nullptr;

TEST_F(TrackJobTest, TracksEveryFrameAccuratelyAndReRunsAreIdempotent) {
  auto store = MakeProject("full", {0, 90, 180});
  TrackJobOptions options;
  options.threads = 2;
  Job job;
  StatusOr<TrackJobResult> result = RunTrackJob(*store, options, &job);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->tasks_planned, 2);
  EXPECT_EQ(result->tasks_run, 2);
  EXPECT_EQ(result->tasks_failed, 0);
  EXPECT_EQ(result->frames_written, 178);
  EXPECT_EQ(result->num_fused, 178);
  EXPECT_NEAR(job.progress(), 1.0, 1e-9);
  auto poses = store->ReadFramePoses(sequence_id_);
  ASSERT_TRUE(poses.ok());
  ASSERT_EQ(poses->size(), 178u);
  for (const FramePose& p : *poses) {
    EXPECT_NE(p.frame, 90);  // keyframes are not overwritten
    EXPECT_EQ(p.source, PoseSource::kFused);
    EXPECT_GT(p.quality.confidence, 0.3);
    EXPECT_GT(p.quality.inliers, 10);
  }
  const double error = MeanVertexError(*poses);
  std::printf("[ figures  ] track job, H.264 320x256, keyframes 0/90/180: mean vertex error %.3f mm, %.1f frames/s\n",
              error, result->frames_per_second);
  EXPECT_LE(error, 2.0);

  // The same inputs again: nothing to do, nothing changes.
  StatusOr<TrackJobResult> again = RunTrackJob(*store, options);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->tasks_skipped, 2);
  EXPECT_EQ(again->tasks_run, 0);
  EXPECT_EQ(again->frames_written, 0);
  auto unchanged = store->ReadFramePoses(sequence_id_);
  ASSERT_TRUE(unchanged.ok());
  ASSERT_EQ(unchanged->size(), poses->size());
  for (size_t i = 0; i < poses->size(); ++i) {
    EXPECT_TRUE((*unchanged)[i].cam_from_twin.IsApprox((*poses)[i].cam_from_twin, 1e-12, 1e-9));
  }

  // Forced re-run: deterministic, so the poses come out the same.
  options.force = true;
  options.threads = 1;
  StatusOr<TrackJobResult> forced = RunTrackJob(*store, options);
  ASSERT_TRUE(forced.ok());
  EXPECT_EQ(forced->tasks_run, 2);
  auto rerun = store->ReadFramePoses(sequence_id_);
  ASSERT_TRUE(rerun.ok());
  ASSERT_EQ(rerun->size(), poses->size());
  for (size_t i = 0; i < poses->size(); ++i) {
    EXPECT_TRUE((*rerun)[i].cam_from_twin.IsApprox((*poses)[i].cam_from_twin, 1e-9, 1e-6)) << (*rerun)[i].frame;
  }
}

TEST_F(TrackJobTest, EditingAKeyframeRetracksOnlyItsNeighbouringIntervals) {
  auto store = MakeProject("edit", {30, 90, 150});
  TrackJobOptions options;
  StatusOr<TrackJobResult> first = RunTrackJob(*store, options);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_EQ(first->tasks_planned, 4);  // before 30, 30-90, 90-150, after 150
  EXPECT_EQ(first->tasks_run, 4);
  auto poses = store->ReadFramePoses(sequence_id_);
  ASSERT_TRUE(poses.ok());
  size_t backward = 0, forward = 0;
  for (const FramePose& p : *poses) {
    if (p.frame < 30) {
      EXPECT_EQ(p.source, PoseSource::kTrackedBackward);
      ++backward;
    }
    if (p.frame > 150) {
      EXPECT_EQ(p.source, PoseSource::kTrackedForward);
      ++forward;
    }
  }
  EXPECT_EQ(backward, 30u);
  EXPECT_EQ(forward, 30u);
  EXPECT_LE(MeanVertexError(*poses), 2.0);

  // Nudge keyframe 150 by 0.2 mm: the intervals 90-150 and after 150 are re-tracked, the others are not.
  Rigid3 nudged = scene_->gt[150];
  nudged.translation.x() += 0.2;
  PutKey(*store, 150, nudged);
  StatusOr<TrackJobResult> second = RunTrackJob(*store, options);
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second->tasks_run, 2);
  EXPECT_EQ(second->tasks_skipped, 2);
  for (const TrackTaskReport& r : second->tasks) {
    const bool touches_150 = r.task.key0 == 150 || r.task.key1 == 150;
    EXPECT_EQ(r.skipped, !touches_150) << r.task.first << "-" << r.task.last;
  }
}

TEST_F(TrackJobTest, ShardsSplitTheWorkAndRangesLimitTheWrites) {
  auto store = MakeProject("shards", {0, 60, 120, 180});
  TrackJobOptions options;
  options.shard_count = 2;
  options.shard_index = 1;
  StatusOr<TrackJobResult> shard1 = RunTrackJob(*store, options);
  ASSERT_TRUE(shard1.ok()) << shard1.status().message();
  ASSERT_EQ(shard1->tasks_planned, 1);  // tasks 0-60, 60-120, 120-180 dealt 0, 1, 0
  EXPECT_EQ(shard1->tasks[0].task.key0, 60);
  EXPECT_EQ(store->CountFramePoses(sequence_id_).value(), 59);
  options.shard_index = 0;
  StatusOr<TrackJobResult> shard0 = RunTrackJob(*store, options);
  ASSERT_TRUE(shard0.ok());
  EXPECT_EQ(shard0->tasks_planned, 2);
  EXPECT_EQ(store->CountFramePoses(sequence_id_).value(), 177);

  // A frame range writes only inside it, and is not recorded as a finished task.
  auto ranged = MakeProject("ranged", {0, 60, 120, 180});
  TrackJobOptions range;
  range.from = 100;
  range.to = 130;
  StatusOr<TrackJobResult> r = RunTrackJob(*ranged, range);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->tasks_planned, 2);
  auto poses = ranged->ReadFramePoses(sequence_id_);
  ASSERT_TRUE(poses.ok());
  EXPECT_EQ(poses->size(), 30u);  // 100..130 without keyframe 120
  for (const FramePose& p : *poses) {
    EXPECT_GE(p.frame, 100);
    EXPECT_LE(p.frame, 130);
  }
  StatusOr<TrackJobResult> full = RunTrackJob(*ranged, TrackJobOptions());
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->tasks_run, 3);
}

// The expert misplaced keyframe 60 by 12 mm. Both tracks arriving at it (forward from 0, backward from 120)
// follow the video and land near the true pose, so the stored arrivals condemn keyframe 60 alone; keyframe 0,
// reached only by the track that started at the misplaced keyframe, is not flagged.
TEST_F(TrackJobTest, AMisplacedKeyframeIsFlaggedByTheStoredArrivals) {
  auto store = MakeProject("mismatch", {0, 60, 120, 180});
  Rigid3 misplaced = scene_->gt[60];
  misplaced.translation.x() += 12.0;
  PutKey(*store, 60, misplaced);
  StatusOr<TrackJobResult> tracked = RunTrackJob(*store, TrackJobOptions());
  ASSERT_TRUE(tracked.ok()) << tracked.status().message();
  auto arrivals = store->ReadTrackArrivals(sequence_id_);
  ASSERT_TRUE(arrivals.ok());
  EXPECT_EQ(arrivals->size(), 6u);  // both ends of the three intervals
  for (const TrackArrival& a : *arrivals) {
    const bool involves_60 = a.keyframe == 60 || a.from_keyframe == 60;
    if (involves_60) EXPECT_GT(a.residual_mm, 6.0) << a.from_keyframe << " -> " << a.keyframe;
    else EXPECT_LT(a.residual_mm, 2.0) << a.from_keyframe << " -> " << a.keyframe;
  }
  auto sequence = store->GetSequence(sequence_id_);
  ASSERT_TRUE(sequence.ok());
  StatusOr<AnomalyCheckResult> check = RunAnomalyCheck(*store, *sequence);
  ASSERT_TRUE(check.ok()) << check.status().message();
  std::vector<int64_t> mismatched;
  for (const AnomalyRecord& a : check->open)
    if (a.type == "keyframe_mismatch") mismatched.push_back(a.first);
  EXPECT_EQ(mismatched, std::vector<int64_t>{60});
}

// Issue 19: review every flag, re-check, re-track the unchanged intervals (forced: new rows, same poses): no flag
// comes back open. Then a keyframe under an accepted flag changes: the re-check re-opens exactly the flags over it.
TEST_F(TrackJobTest, ReviewsSurviveReChecksAndReTrackingAndReopenWhenAKeyframeChanges) {
  auto store = MakeProject("reviews", {0, 60, 120, 180});
  Rigid3 misplaced = scene_->gt[60];
  misplaced.translation.x() += 12.0;
  PutKey(*store, 60, misplaced);
  ASSERT_TRUE(RunTrackJob(*store, TrackJobOptions()).ok());
  auto sequence = store->GetSequence(sequence_id_);
  ASSERT_TRUE(sequence.ok());
  auto first = RunAnomalyCheck(*store, *sequence);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_FALSE(first->open.empty());
  const int64_t num_flags = static_cast<int64_t>(first->open.size());
  UndoStack history(*store);
  std::vector<std::unique_ptr<EditCommand>> reviews;
  for (const AnomalyRecord& a : first->open)
    reviews.push_back(MakeReviewAnomaly(sequence_id_, a.id, ReviewState::kAccepted, "seen"));
  ASSERT_TRUE(history.ApplyGroup("accept all", std::move(reviews)).ok());

  auto count_open = [&]() {
    int64_t n = 0;
    const auto flags = store->ListAnomalies(sequence_id_);
    for (const AnomalyRecord& a : flags.value()) n += a.review == ReviewState::kOpen;
    return n;
  };
  auto recheck = RunAnomalyCheck(*store, *sequence);
  ASSERT_TRUE(recheck.ok());
  EXPECT_EQ(recheck->reviewed_kept, num_flags);
  EXPECT_EQ(count_open(), 0);
  TrackJobOptions force;
  force.force = true;
  auto retracked = RunTrackJob(*store, force);
  ASSERT_TRUE(retracked.ok()) << retracked.status().message();
  EXPECT_EQ(retracked->tasks_run, 3);
  auto after_track = RunAnomalyCheck(*store, *sequence);
  ASSERT_TRUE(after_track.ok());
  EXPECT_TRUE(after_track->open.empty()) << after_track->open.front().type << " at " << after_track->open.front().first;
  EXPECT_TRUE(after_track->reopened.empty());
  EXPECT_EQ(after_track->reviewed_kept, num_flags);
  EXPECT_EQ(count_open(), 0);

  // The expert moves keyframe 60 a little (not re-tracked): the mismatch is still detected, over other poses.
  misplaced.translation.y() += 1.0;
  PutKey(*store, 60, misplaced);
  std::vector<int64_t> over_60;
  int64_t mismatch_id = 0;
  std::string listed;
  const auto before_change = store->ListAnomalies(sequence_id_);
  for (const AnomalyRecord& a : before_change.value()) {
    if (a.first <= 60 && 60 <= a.last) over_60.push_back(a.id);
    if (a.type == "keyframe_mismatch" && a.first == 60) mismatch_id = a.id;
    listed += a.type + " " + std::to_string(a.first) + ".." + std::to_string(a.last) + "; ";
  }
  ASSERT_NE(mismatch_id, 0) << listed;
  const size_t audit_rows = store->ReadAudit()->size();
  auto changed = RunAnomalyCheck(*store, *sequence);
  ASSERT_TRUE(changed.ok());
  std::vector<int64_t> reopened;
  for (const AnomalyRecord& a : changed->reopened) {
    reopened.push_back(a.id);
    EXPECT_NE(a.note.find("changed since the review (accepted by "), std::string::npos) << a.note;
  }
  // The mismatch flag is re-opened, and only flags over frame 60 can be (one no longer detected stays accepted).
  EXPECT_EQ(std::count(reopened.begin(), reopened.end(), mismatch_id), 1);
  for (int64_t id : reopened) EXPECT_EQ(std::count(over_60.begin(), over_60.end(), id), 1) << id;
  EXPECT_EQ(count_open(), static_cast<int64_t>(reopened.size() + changed->open.size()));
  int64_t reopen_rows = 0;
  auto audit = store->ReadAudit();
  for (size_t i = audit_rows; i < audit->size(); ++i) reopen_rows += (*audit)[i].action == "reopen_anomaly";
  EXPECT_EQ(reopen_rows, static_cast<int64_t>(reopened.size()));
}

TEST_F(TrackJobTest, BadInputFailsWithAMessageAndWritesNothing) {
  auto none = MakeProject("none", {});
  StatusOr<TrackJobResult> r = RunTrackJob(*none, TrackJobOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no keyframes"), std::string::npos) << r.status().message();

  auto away = MakeProject("away", {0, 90});
  PutKey(*away, 90, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.0, 900.0, 170.0)));
  r = RunTrackJob(*away, TrackJobOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("projects outside the image"), std::string::npos) << r.status().message();
  EXPECT_EQ(away->CountFramePoses(sequence_id_).value(), 0);

  TrackJobOptions bad;
  bad.threads = 0;
  EXPECT_FALSE(RunTrackJob(*away, bad).ok());
  EXPECT_EQ(away->CountFramePoses(sequence_id_).value(), 0);
}

TEST(TrackPlan, TasksShardsAndBadKeyframes) {
  std::vector<PlanKeyframe> keys = {{300, Rigid3()}, {0, Rigid3()}, {600, Rigid3()}};
  auto plan = PlanTrackTasks(keys, 1000);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->size(), 3u);  // 0-300, 300-600, after 600 (nothing before frame 0)
  EXPECT_EQ((*plan)[0].kind, TrackTaskKind::kInterval);
  EXPECT_EQ((*plan)[0].first, 1);
  EXPECT_EQ((*plan)[0].last, 299);
  EXPECT_EQ((*plan)[2].kind, TrackTaskKind::kAfter);
  EXPECT_EQ((*plan)[2].last, 999);
  EXPECT_EQ(ShardTasks(*plan, 0, 2).size(), 2u);
  EXPECT_EQ(ShardTasks(*plan, 1, 2).size(), 1u);
  EXPECT_EQ(ShardTasks(*plan, 1, 2)[0].key0, 300);
  auto ranged = PlanTrackTasks(keys, 1000, 350, 400);
  ASSERT_TRUE(ranged.ok());
  ASSERT_EQ(ranged->size(), 1u);
  EXPECT_EQ((*ranged)[0].key0, 300);

  keys.push_back({1000, Rigid3()});
  auto outside = PlanTrackTasks(keys, 1000);
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.status().message().find("outside the video"), std::string::npos);
  EXPECT_FALSE(PlanTrackTasks({}, 1000).ok());

  EXPECT_EQ(ParseShard("2/3").value(), std::make_pair(1, 3));
  EXPECT_FALSE(ParseShard("0/3").ok());
  EXPECT_FALSE(ParseShard("4/3").ok());
  EXPECT_FALSE(ParseShard("1/2x").ok());

  // Signatures change with a keyframe's pose and only for tasks that use it.
  std::vector<PlanKeyframe> a = {{0, Rigid3()}, {300, Rigid3()}, {600, Rigid3()}};
  std::vector<PlanKeyframe> b = a;
  b[2].cam_from_twin.translation.x() = 0.1;
  auto tasks = PlanTrackTasks(a, 1000).value();
  EXPECT_EQ(TaskSignature(tasks[0], a, 1000, "s"), TaskSignature(tasks[0], b, 1000, "s"));
  EXPECT_NE(TaskSignature(tasks[1], a, 1000, "s"), TaskSignature(tasks[1], b, 1000, "s"));
  EXPECT_NE(TaskSignature(tasks[0], a, 1000, "s"), TaskSignature(tasks[0], a, 1000, "t"));
}

}  // namespace
}  // namespace twinlabel
