// Scale (issue 12): a 300,000-frame sequence (synthesised poses, no video) written, reopened and read back the way
// Session::Open/Reload does, with exact values checked at every frame. Prints the times and the peak memory.
// Times are this thread's CPU seconds (the store works in the calling thread): on the shared, overloaded build
// machine wall time mostly measures the other jobs. They are not checked under the sanitizers (TWINLABEL_SANITIZED,
// set by `make test-sanitize`), where only correctness is.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "labelling/export_selection.h"
#include "labelling/project_store.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

// CPU seconds of this thread.
double CpuNow() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

long PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024;
}

// The pose of frame f: a slow rotation about a tilted axis and a drifting translation (mm).
Rigid3 PoseOf(int64_t f) {
  const double angle = 1e-5 * static_cast<double>(f);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 3).normalized()));
  return Rigid3(q, Eigen::Vector3d(1e-4 * f, -2e-4 * f, 150.0 + std::sin(1e-3 * f)));
}

PoseSource SourceOf(int64_t f) {
  return f % 7 == 0 ? PoseSource::kFused : f % 2 == 0 ? PoseSource::kTrackedForward : PoseSource::kTrackedBackward;
}

TEST(Scale, ThreeHundredThousandFramesReopenCompleteAndQuickly) {
  constexpr int64_t kFrames = 300000;
  const bool sanitized = std::getenv("TWINLABEL_SANITIZED") != nullptr;
  testing_util::TempDir dir;
  const std::string path = dir.File("scale.twinlabel");
  int64_t sequence_id = 0;
  double write_s = 0;
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    SequenceRecord seq;
    seq.name = "long";
    seq.video_path = "long.mp4";
    seq.frame_count = kFrames;
    seq.fps = 50;
    seq.width = 640;
    seq.height = 512;
    auto id = (*store)->AddSequence(seq);
    ASSERT_TRUE(id.ok()) << id.status().message();
    sequence_id = *id;
    std::vector<FramePose> poses(kFrames);
    for (int64_t f = 0; f < kFrames; ++f) {
      poses[f].frame = f;
      poses[f].cam_from_twin = PoseOf(f);
      poses[f].source = SourceOf(f);
      poses[f].quality.inliers = f % 97;
      poses[f].quality.confidence = 0.5 + 0.5 * std::cos(1e-2 * f);
    }
    for (int64_t f = 0; f < kFrames; f += 1000) {  // 300 keyframes, one every 20 s of video
      KeyframeRecord k;
      k.sequence_id = sequence_id;
      k.frame = f;
      k.cam_from_twin = PoseOf(f);
      ASSERT_TRUE((*store)->PutKeyframe(k).ok());
    }
    const double t0 = CpuNow();
    ASSERT_TRUE((*store)->WriteFramePoses(sequence_id, poses).ok());
    write_s = CpuNow() - t0;
  }

  // Open as the GUI does: the store, the sequences, the keyframes and every pose into the session's maps.
  const auto wall0 = std::chrono::steady_clock::now();
  const double t0 = CpuNow();
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto sequences = (*store)->ListSequences();
  ASSERT_TRUE(sequences.ok());
  ASSERT_EQ(sequences->size(), 1u);
  EXPECT_EQ(sequences->front().frame_count, kFrames);
  auto keyframes = (*store)->ListKeyframes(sequence_id);
  auto poses = (*store)->ReadFramePoses(sequence_id);
  ASSERT_TRUE(keyframes.ok() && poses.ok());
  std::map<int64_t, KeyframeRecord> key_map;
  for (KeyframeRecord& k : *keyframes) key_map[k.frame] = std::move(k);
  std::map<int64_t, FramePose> pose_map;
  for (FramePose& p : *poses) pose_map[p.frame] = std::move(p);
  const double open_s = CpuNow() - t0;
  const double open_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  ASSERT_EQ(pose_map.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(key_map.size(), 300u);
  int64_t expected = 0, mismatches = 0;
  for (const auto& [frame, p] : pose_map) {
    if (frame != expected++ || p.source != SourceOf(frame) || p.quality.inliers != frame % 97 ||
        (p.cam_from_twin.translation - PoseOf(frame).translation).norm() > 1e-9 ||
        p.cam_from_twin.rotation.angularDistance(PoseOf(frame).rotation) > 1e-9)
      ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
  auto range = (*store)->ReadFramePoses(sequence_id, 150000, 150099);
  ASSERT_TRUE(range.ok());
  ASSERT_EQ(range->size(), 100u);
  EXPECT_EQ(range->front().frame, 150000);
  EXPECT_EQ(range->back().frame, 150099);
  auto count = (*store)->CountFramePoses(sequence_id);
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, kFrames);

  // What the timeline reads per drawn frame (ui/timeline_panel.cpp): for each of 1920 pixel columns over the
  // whole sequence, the first keyframe and the first pose in the column's frame range.
  const int kWidth = 1920;
  const double t1 = CpuNow();
  constexpr int kDraws = 20;
  int covered = 0, keyed = 0;
  for (int draw = 0; draw < kDraws; ++draw) {
    covered = keyed = 0;
    for (int px = 0; px < kWidth; ++px) {
      const int64_t a = px * kFrames / kWidth, b = std::max(a, (px + 1) * kFrames / kWidth - 1);
      auto k = key_map.lower_bound(a);
      if (k != key_map.end() && k->first <= b) ++keyed;
      else if (auto p = pose_map.lower_bound(a); p != pose_map.end() && p->first <= b) ++covered;
    }
  }
  const double draw_ms = 1e3 * (CpuNow() - t1) / kDraws;
  EXPECT_EQ(keyed, 300);
  EXPECT_EQ(covered, kWidth - 300);

  std::printf("[ figures  ] %lld frames, CPU: write %.2f s, open + read into maps %.2f s (wall %.2f s), timeline "
              "coverage %.3f ms per draw (%d px); peak RSS %ld MiB%s\n",
              static_cast<long long>(kFrames), write_s, open_s, open_wall_s, draw_ms, kWidth, PeakRssMiB(),
              sanitized ? " (sanitized build: times not checked)" : "");
  if (!sanitized) {
    // Targets: open < 1 s and the timeline's reads a small part of a 60 fps frame (16.7 ms).
    EXPECT_LT(open_s, 1.0);
    EXPECT_LT(draw_ms, 4.0);
  }
  store->reset();
  EXPECT_EQ(testing_util::IntegrityCheck(path), "ok");
}


// The export's frame selection with thousands of flags (the sweep that replaced a look at every flag for every
// frame, quadratic at scale: bench_scale) against the definition checked frame by frame: random flag ranges in all
// four review states, inverted and single-frame ranges, flags reaching past the poses, stride, range and
// include_flagged.
TEST(Scale, ExportSelectionUnderThousandsOfFlagsMatchesTheFrameByFrameRule) {
  constexpr int64_t kFrames = 20000;
  testing_util::TempDir dir;
  auto store = ProjectStore::Create(dir.File("flags.twinlabel"));
  ASSERT_TRUE(store.ok()) << store.status().message();
  SequenceRecord seq;
  seq.name = "flags";
  seq.video_path = "flags.mp4";
  seq.frame_count = kFrames + 100;
  auto id = (*store)->AddSequence(seq);
  ASSERT_TRUE(id.ok());
  std::vector<FramePose> poses;
  for (int64_t f = 0; f < kFrames; ++f) {
    if (f % 11 == 5) continue;  // frames without a pose
    FramePose p;
    p.frame = f;
    p.cam_from_twin = PoseOf(f);
    p.source = SourceOf(f);
    poses.push_back(p);
  }
  ASSERT_TRUE((*store)->WriteFramePoses(*id, poses).ok());
  std::vector<KeyframeRecord> keys;
  for (int64_t f = 3; f < kFrames; f += 250) {
    KeyframeRecord k;
    k.sequence_id = *id;
    k.frame = f;
    k.cam_from_twin = PoseOf(f);
    keys.push_back(k);
  }
  ASSERT_TRUE((*store)->ImportKeyframes(*id, keys, "test").ok());
  std::mt19937 rng(12);
  std::uniform_int_distribution<int64_t> start(0, kFrames + 30), length(0, 60), state(0, 3);
  std::vector<AnomalyRecord> flags;
  for (int i = 0; i < 3000; ++i) {
    AnomalyRecord a;
    a.type = "abrupt_translation";
    a.first = start(rng);
    a.last = a.first + length(rng);
    flags.push_back(a);
  }
  auto ids = (*store)->AddAnomalies(*id, flags);
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  for (size_t i = 0; i < ids->size(); ++i) {
    const auto review = static_cast<ReviewState>(state(rng));
    if (review != ReviewState::kOpen) ASSERT_TRUE((*store)->ReviewAnomaly((*ids)[i], review, "").ok());
  }
  auto stored = (*store)->ListAnomalies(*id);
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->size(), 3000u);
  std::map<int64_t, bool> is_key;
  for (const FramePose& p : poses) is_key[p.frame] = false;
  for (const KeyframeRecord& k : keys) is_key[k.frame] = true;

  for (const auto& [stride, first, last, include_flagged] :
       std::vector<std::tuple<int64_t, int64_t, int64_t, bool>>{{1, 0, INT64_MAX, false},
                                                                {1, 0, INT64_MAX, true},
                                                                {3, 1000, 15000, false},
                                                                {7, 4321, 4321 + 700, true}}) {
    ExportFilter filter;
    filter.stride = stride;
    filter.first = first;
    filter.last = last;
    filter.include_flagged = include_flagged;
    auto got = SelectExportFrames(**store, (*store)->FindSequence("flags").value(), filter);
    ASSERT_TRUE(got.ok()) << got.status().message();
    std::vector<int64_t> want;
    int64_t want_flagged = 0, want_review = 0;
    for (const auto& [frame, keyframe] : is_key) {
      if (frame < first || frame > last || (frame - first) % stride != 0) continue;
      bool open = false, excluded = false;
      for (const AnomalyRecord& a : *stored) {
        if (frame < a.first || frame > a.last) continue;
        excluded |= a.review == ReviewState::kExcluded;
        open |= a.review == ReviewState::kOpen;
      }
      if (excluded) ++want_review;
      else if (open && !include_flagged) ++want_flagged;
      else want.push_back(frame);
    }
    std::vector<int64_t> frames;
    for (const ExportFrame& f : got->frames) {
      frames.push_back(f.frame);
      EXPECT_EQ(f.is_keyframe, is_key[f.frame]) << f.frame;
    }
    EXPECT_EQ(frames, want) << "stride " << stride << " from " << first;
    EXPECT_EQ(got->excluded_flagged, want_flagged);
    EXPECT_EQ(got->excluded_review, want_review);
    EXPECT_GT(want_review, 0);
    if (!include_flagged) EXPECT_GT(want_flagged, 0);
  }
}

}  // namespace
}  // namespace twinlabel
