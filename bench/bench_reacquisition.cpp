// Frames one keyframe labels on a hostile recording: a degraded synthetic sequence (twinlabel synth --preset
// degraded: black and blank interruptions, smoke, sliding speculars, blur bursts, exposure steps and flicker,
// barrel distortion, duplicated frames, a burned-in console overlay, the organ leaving the view) with keyframes only
// at its two ends, tracked by the project's track job with re-acquisition and, as the reference in the same run,
// without it (a direction stops after 15 lost frames and fusion interpolates what it did not reach, the earlier
// behaviour). Scored against the exact ground truth and the per-frame truth of what is visible (conditions.json):
// mean and p95 vertex error over the visible frames that got a pose, the share of visible frames posed by tracking
// or re-acquisition, poses stored on frames where the organ cannot be seen (goal: none), the cost of a
// re-acquisition attempt, and frames per keyframe labelled within 2 mm.
// Usage: bench_reacquisition [--frames N (3000)] [--size WxH (640x512)] [--seed S (1)] [--out DIR] [--threads T (2)]
//        [--reference 0|1 (1: also run the earlier behaviour)] [--per-frame FILE (CSV: each frame's truth, source
//        and vertex error with re-acquisition)] [--min-contrast C (the tracker's, default 0.12)]
//        [--backfill-min-contrast C (the back-fill's, default 0.07)] [--max-backfill N (frames, default 120)]
//        [--ap3p-ransac 0|1 (searches' RANSAC on AP3P samples, default 0)] [--parallel-views 0|1 (default 1)]
//        bench_reacquisition --scene DIR   (a folder written by `twinlabel synth --preset degraded`: no rendering)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "assets/pose_track.h"
#include "assets/synth_conditions.h"
#include "assets/synth_scene.h"
#include "assets/synth_writer.h"
#include "assets/twin_io.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "labelling/project_store.h"
#include "labelling/track_job.h"
#include "tracking/registration_metrics.h"
#include "tracking/view_search_profile.h"

namespace tl = twinlabel;
namespace fs = std::filesystem;

namespace {

struct Score {
  int visible = 0, invisible = 0;
  int posed_visible = 0, tracked_visible = 0, interpolated_visible = 0, posed_invisible = 0;
  int within_2mm = 0;
  double mean_mm = 0, p95_mm = 0;
};

Score Evaluate(tl::ProjectStore& store, int64_t sequence_id, const tl::PoseTrack& gt,
               const tl::SynthConditions& conditions, const tl::PatientTwin& twin, FILE* per_frame) {
  Score s;
  if (per_frame) std::fprintf(per_frame, "frame,visible,smoke_density,conditions,source,vertex_error_mm\n");
  auto poses = store.ReadFramePoses(sequence_id);
  auto keys = store.ListKeyframes(sequence_id);
  if (!poses.ok() || !keys.ok()) {
    std::fprintf(stderr, "cannot read the poses\n");
    std::exit(1);
  }
  std::vector<const tl::FramePose*> by_frame(conditions.frames.size(), nullptr);
  for (const tl::FramePose& p : *poses) by_frame[static_cast<size_t>(p.frame)] = &p;
  std::vector<bool> keyframe(conditions.frames.size(), false);
  for (const tl::KeyframeRecord& k : *keys) keyframe[static_cast<size_t>(k.frame)] = true;
  std::vector<double> errors;
  for (size_t i = 0; i < conditions.frames.size(); ++i) {
    if (keyframe[i]) continue;
    const bool visible = conditions.frames[i].visible;
    visible ? ++s.visible : ++s.invisible;
    const tl::FramePose* p = by_frame[i];
    double e = 0, n = 0;  // mean over every vertex of every structure
    if (p) {
      for (const tl::TwinStructure& st : twin.structures) {
        const double count = static_cast<double>(st.mesh.positions.size());
        e += count * tl::MeanVertexError(st.mesh, p->cam_from_twin, gt.frames[i].cam_from_twin);
        n += count;
      }
      e /= std::max(1.0, n);
    }
    if (per_frame) {
      std::string names;
      for (const std::string& c : conditions.frames[i].conditions) names += (names.empty() ? "" : " ") + c;
      std::fprintf(per_frame, "%zu,%d,%.3f,%s,%s,%.4f\n", i, visible ? 1 : 0, conditions.frames[i].smoke_density,
                   names.c_str(), p ? tl::PoseSourceName(p->source) : "none", p ? e : -1.0);
    }
    if (!p) continue;
    if (!visible) {
      ++s.posed_invisible;
      continue;
    }
    ++s.posed_visible;
    if (p->source == tl::PoseSource::kInterpolated) ++s.interpolated_visible; else ++s.tracked_visible;
    errors.push_back(e);
    if (e <= 2.0) ++s.within_2mm;
  }
  if (!errors.empty()) {
    for (double e : errors) s.mean_mm += e / errors.size();
    std::sort(errors.begin(), errors.end());
    s.p95_mm = errors[std::min(errors.size() - 1, static_cast<size_t>(0.95 * errors.size()))];
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 3000, width = 640, height = 512, threads = 2;
  uint32_t seed = 1;
  std::string out = (fs::temp_directory_path() / "twinlabel_bench_reacquisition").string();
  std::string scene_dir, per_frame_path;
  bool reference = true;
  double min_contrast = -1, backfill_min_contrast = -1;
  int max_backfill = -1;
  bool ap3p_ransac = false, parallel_views = true;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--size")) std::sscanf(argv[i + 1], "%dx%d", &width, &height);
    else if (!std::strcmp(argv[i], "--seed")) seed = static_cast<uint32_t>(std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--scene")) scene_dir = argv[i + 1];
    else if (!std::strcmp(argv[i], "--per-frame")) per_frame_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--reference")) reference = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--min-contrast")) min_contrast = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--backfill-min-contrast")) backfill_min_contrast = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--max-backfill")) max_backfill = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--ap3p-ransac")) ap3p_ransac = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--parallel-views")) parallel_views = std::atoi(argv[i + 1]) != 0;
  }
  tl::SynthWriteResult written;
  const tl::SynthWriteResult* files = &written;
  if (!scene_dir.empty()) {
    out = scene_dir;
    written.video_path = (fs::path(out) / "video.mp4").string();
    written.calibration_path = (fs::path(out) / "calib.yaml").string();
    written.twin_path = (fs::path(out) / "twin" / "twin.json").string();
    written.ground_truth_path = (fs::path(out) / "gt.json").string();
  } else {
    tl::SynthSceneOptions options;
    options.preset = tl::SynthPreset::kDegraded;
    options.num_frames = frames;
    options.width = width;
    options.height = height;
    options.seed = seed;
    fs::create_directories(out);
    const auto t0 = std::chrono::steady_clock::now();
    const tl::SynthScene scene = tl::MakeSynthScene(options);
    tl::SynthWriteOptions write;
    write.threads = threads;
    tl::StatusOr<tl::SynthWriteResult> made = tl::WriteSynthScene(out, scene, write);
    if (!made.ok()) {
      std::fprintf(stderr, "synth: %s\n", made.status().message().c_str());
      return 1;
    }
    written = *made;
    std::printf("scene: %d frames %dx%d seed %u, rendered in %.1f s (%s)\n", frames, width, height, seed,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), out.c_str());
  }
  auto conditions = tl::ReadSynthConditions((fs::path(out) / "conditions.json").string());
  auto gt = tl::ReadPoseTrack(files->ground_truth_path);
  auto twin = tl::LoadTwin(files->twin_path);
  if (!conditions.ok() || !gt.ok() || !twin.ok()) {
    std::fprintf(stderr, "cannot read the scene's truth\n");
    return 1;
  }
  frames = static_cast<int>(conditions->frames.size());
  // Keyframes at the first and last visible frames only.
  int64_t first = 0, last = frames - 1;
  while (first < last && !conditions->frames[static_cast<size_t>(first)].visible) ++first;
  while (last > first && !conditions->frames[static_cast<size_t>(last)].visible) --last;

  const char* names[2] = {"without re-acquisition (reference)", "with re-acquisition"};
  Score scores[2];
  double seconds[2] = {0, 0};
  tl::TrackJobResult results[2];
  tl::ViewSearchProfile searches[2], closures[2];
  for (int run = reference ? 0 : 1; run < 2; ++run) {
    const std::string project = (fs::path(out) / ("bench" + std::to_string(run) + ".twinlabel")).string();
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(project + suffix);
    auto store = tl::ProjectStore::Create(project);
    if (!store.ok()) return 1;
    tl::AddSequenceOptions add;
    add.video_path = files->video_path;
    add.calibration_path = files->calibration_path;
    add.twin_path = files->twin_path;
    auto added = tl::AddSequenceFromFiles(**store, add);
    if (!added.ok()) {
      std::fprintf(stderr, "%s\n", added.status().message().c_str());
      return 1;
    }
    tl::KeyframeImportOptions import;
    import.frames = {first, last};
    if (!tl::ImportKeyframesFromTrack(**store, added->sequence, *gt, import, "gt.json").ok()) return 1;
    tl::TrackJobOptions track;
    track.threads = threads;
    track.propagation.reacquire = run == 1;
    if (min_contrast >= 0) track.propagation.tracker.min_contrast = min_contrast;
    if (backfill_min_contrast >= 0) track.propagation.backfill_min_contrast = backfill_min_contrast;
    if (max_backfill >= 0) track.propagation.max_backfill_frames = max_backfill;
    track.propagation.database.ap3p_ransac = ap3p_ransac;
    track.propagation.database.parallel_views = parallel_views;
    if (run == 0) track.max_interpolation_s = -1, track.propagation.fusion.max_interpolated_frames = -1;
    tl::ResetGlobalViewSearchProfiles();
    const auto t1 = std::chrono::steady_clock::now();
    auto result = tl::RunTrackJob(**store, track);
    seconds[run] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    searches[run] = tl::GlobalViewSearchProfile(tl::ViewSearchKind::kReacquire);
    closures[run] = tl::GlobalViewSearchProfile(tl::ViewSearchKind::kLoopClosure);
    if (!result.ok()) {
      std::fprintf(stderr, "track: %s\n", result.status().message().c_str());
      return 1;
    }
    results[run] = *result;
    FILE* per_frame = run == 1 && !per_frame_path.empty() ? std::fopen(per_frame_path.c_str(), "w") : nullptr;
    scores[run] = Evaluate(**store, added->sequence.id, *gt, *conditions, *twin, per_frame);
    if (per_frame) std::fclose(per_frame);
  }
  for (int run = reference ? 0 : 1; run < 2; ++run) {
    const Score& s = scores[run];
    const tl::TrackJobResult& r = results[run];
    std::printf("\n%s: %.1f s, %.0f frames/s\n", names[run], seconds[run], frames / seconds[run]);
    std::printf("  visible frames %d, posed %d (tracked or re-acquired %d = %.1f %%, interpolated %d)\n", s.visible,
                s.posed_visible, s.tracked_visible, 100.0 * s.tracked_visible / std::max(1, s.visible),
                s.interpolated_visible);
    std::printf("  frames where the organ cannot be seen: %d, of which posed: %d\n", s.invisible, s.posed_invisible);
    std::printf("  vertex error over posed visible frames: mean %.2f mm, p95 %.2f mm; within 2 mm: %d\n", s.mean_mm,
                s.p95_mm, s.within_2mm);
    std::printf("  re-acquisitions %lld, database searches %lld at %.1f ms each; lost frames: no content %lld, "
                "not found %lld\n", static_cast<long long>(r.reacquisitions),
                static_cast<long long>(r.reacquire_attempts), r.reacquire_ms_per_attempt,
                static_cast<long long>(r.num_lost_no_content), static_cast<long long>(r.num_lost_not_found));
    std::printf("  frames per keyframe within 2 mm: %.0f (2 keyframes)\n", s.within_2mm / 2.0);
    if (searches[run].searches > 0)
      std::printf("  database searches by stage (%lld searches, wall clock):\n%s",
                  static_cast<long long>(searches[run].searches), searches[run].Summary().c_str());
    if (closures[run].searches > 0)
      std::printf("  loop closures by stage (%lld attempts, wall clock):\n%s",
                  static_cast<long long>(closures[run].searches), closures[run].Summary().c_str());
  }
  if (reference)
    std::printf("\nratio with / without re-acquisition: frames within 2 mm %.2f, tracked share %.2f, mean error %.2f\n",
              static_cast<double>(scores[1].within_2mm) / std::max(1, scores[0].within_2mm),
              static_cast<double>(scores[1].tracked_visible) / std::max(1, scores[0].tracked_visible),
              scores[1].mean_mm / std::max(1e-9, scores[0].mean_mm));
  return 0;
}
