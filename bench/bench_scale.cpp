// Linearity of the tracking and export paths (issue 12): the non-image work of `twinlabel track` (plan and task
// signatures, fusion of forward and backward tracks, the per-task store transaction), the anomaly check, pose
// export (`twinlabel poses export`) and CSV export (`twinlabel export --format csv`) on synthesised poses of a
// sequence of N frames, for several N with the same density of keyframes and flags. Each N runs in its own child
// process, so its peak memory is its own. Prints per phase the CPU microseconds per frame, the ratio to the
// smallest N (1 = linear) and the phase's peak memory above what the process held before it.
// The image part of tracking (decode, KLT, PnP) is per frame by construction and measured by bench_tracking.
// Usage: bench_scale [--flag-every F] [N ...]   (default 3000 30000 300000, a reviewed flag every 500 frames)
#include <malloc.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "assets/pose_track.h"
#include "core/job.h"
#include "labelling/anomaly_check.h"
#include "labelling/dataset_export.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_store.h"
#include "labelling/track_job.h"
#include "labelling/tracked_poses.h"
#include "tracking/track_fusion.h"
#include "tracking/track_plan.h"

namespace tl = twinlabel;
namespace fs = std::filesystem;

namespace {

constexpr int64_t kKeyframeEvery = 100;  // dense: 3,000 keyframes at 300k frames (the study had one per ~1,300)
int64_t flag_every = 500;                // one reviewed anomaly flag per 500 frames (--flag-every), 20 frames long

double CpuNow() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Resident and peak-resident memory (MiB) from /proc/self/status; ResetPeak makes VmHWM start again from VmRSS.
double StatusMiB(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::atof(line.c_str() + std::string(key).size()) / 1024.0;
  }
  return -1;
}
void ResetPeak() { std::ofstream("/proc/self/clear_refs") << "5"; }

tl::Rigid3 PoseOf(int64_t f) {
  const double a = 1e-4 * static_cast<double>(f % 20000);
  return tl::Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d(1, 2, 3).normalized())),
                    Eigen::Vector3d(5 * std::sin(1e-3 * f), 3 * std::cos(1e-3 * f), 150 + 10 * std::sin(3e-4 * f)));
}

// A track's pose at frame f: the true pose with a drift growing with the distance from its keyframe.
tl::TrackedPose Tracked(int64_t f, int64_t from_key) {
  tl::TrackedPose p;
  p.index = f;
  const double d = 0.01 * static_cast<double>(std::abs(f - from_key));
  p.cam_from_twin = PoseOf(f) * tl::Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(d, -d, 0.5 * d));
  p.quality.features = 120;
  p.quality.inliers = 90 + static_cast<int>(f % 20);
  p.quality.inlier_ratio = 0.8;
  p.quality.median_reprojection_px = 0.6;
  p.quality.visible_fraction = 0.7;
  p.quality.confidence = 0.85;
  return p;
}

struct Phase {
  const char* name;
  double cpu_s = 0, wall_s = 0, peak_mib = 0, hwm_mib = 0;  // peak above the phase's start; absolute peak
};

// Phase timer; it first hands freed heap back to the system so that the phase's peak counts its own memory.
struct Meter {
  double rss0 = (malloc_trim(0), ResetPeak(), StatusMiB("VmRSS:"));
  double cpu0 = CpuNow();
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  Phase Stop(const char* name) const {
    return {name, CpuNow() - cpu0,
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(),
            StatusMiB("VmHWM:") - rss0, StatusMiB("VmHWM:")};
  }
};

void Check(const tl::Status& s, const char* what) {
  if (!s.ok()) {
    std::fprintf(stderr, "bench_scale: %s: %s\n", what, s.message().c_str());
    std::exit(1);
  }
}

// Runs every phase for n frames; writes one line per phase to `out`: name cpu_s wall_s peak_mib.
int RunOne(int64_t n, FILE* out) {
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_bench_scale_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "scale.twinlabel").string();
  auto created = tl::ProjectStore::Create(path);
  Check(created.status(), "create");
  tl::ProjectStore& store = **created;
  tl::SequenceRecord seq;
  seq.name = "long";
  seq.patient_id = "P1";
  seq.video_path = "long.mp4";
  seq.frame_count = n;
  seq.fps = 50;
  seq.width = 640;
  seq.height = 512;
  seq.fx = seq.fy = 800;
  seq.cx = 320;
  seq.cy = 256;
  auto seq_id = store.AddSequence(seq);
  Check(seq_id.status(), "add sequence");
  seq.id = *seq_id;
  std::vector<tl::KeyframeRecord> keys;
  for (int64_t f = 0; f < n; f += kKeyframeEvery) {
    tl::KeyframeRecord k;
    k.sequence_id = seq.id;
    k.frame = f;
    k.cam_from_twin = PoseOf(f);
    keys.push_back(k);
  }
  Check(store.ImportKeyframes(seq.id, keys, "bench").status(), "keyframes");
  std::vector<Phase> phases;

  // 1. Plan as RunTrackJob does: keyframes from the store, tasks, each task's signature and stored signature.
  Meter m1;
  auto records = store.ListKeyframes(seq.id);
  Check(records.status(), "list keyframes");
  std::vector<tl::PlanKeyframe> plan_keys;
  for (const tl::KeyframeRecord& k : *records) plan_keys.push_back({k.frame, k.cam_from_twin});
  auto plan = tl::PlanTrackTasks(plan_keys, n);
  Check(plan.status(), "plan");
  std::vector<std::string> signatures;
  for (const tl::TrackTask& t : *plan) {
    signatures.push_back(tl::TaskSignature(t, plan_keys, n, "bench-settings"));
    Check(store.GetSetting(tl::TrackSignatureKey(seq.id, t)).status(), "get setting");
  }
  phases.push_back(m1.Stop("plan+signatures"));

  // 2. Fusion of each interval's synthesised forward and backward tracks, and the rows and arrivals to store.
  Meter m2;
  tl::FusionOptions fusion;
  fusion.pivot_in_twin = Eigen::Vector3d(0, 0, 0);
  std::vector<std::vector<tl::FramePose>> task_rows;
  std::vector<std::vector<tl::TrackArrival>> task_arrivals;
  for (const tl::TrackTask& t : *plan) {
    std::vector<tl::PropagatedPose> poses;
    std::vector<tl::TrackArrival> arrivals;
    if (t.kind == tl::TrackTaskKind::kInterval) {
      tl::IntervalTracks tracks;
      tracks.k0 = t.key0;
      tracks.k1 = t.key1;
      tracks.pose0 = PoseOf(t.key0);
      tracks.pose1 = PoseOf(t.key1);
      for (int64_t f = t.key0 + 1; f <= t.key1; ++f) tracks.forward.push_back(Tracked(f, t.key0));
      for (int64_t f = t.key1 - 1; f >= t.key0; --f) tracks.backward.push_back(Tracked(f, t.key1));
      tl::IntervalFusionResult r = tl::FuseInterval(tracks, fusion);
      poses = std::move(r.poses);
      arrivals = tl::ArrivalsOfInterval(t.key0, tracks.pose0, t.key1, tracks.pose1, tracks.forward, tracks.backward,
                                        fusion.pivot_in_twin, fusion.twin_radius_mm);
    } else {
      std::vector<tl::TrackedPose> track;
      const int64_t key = t.kind == tl::TrackTaskKind::kAfter ? t.key0 : t.key1;
      for (int64_t f = t.first; f <= t.last; ++f) track.push_back(Tracked(f, key));
      poses = tl::OpenEndPoses(track, t.kind == tl::TrackTaskKind::kAfter);
    }
    task_rows.push_back(tl::ToFramePoses(poses));
    task_arrivals.push_back(std::move(arrivals));
  }
  phases.push_back(m2.Stop("fusion"));

  // 3. The store writes of RunTrackJob, one transaction per task: clear the task's computed poses, write its
  // rows and arrivals, record its signature.
  Meter m3;
  int64_t written = 0;
  for (size_t i = 0; i < plan->size(); ++i) {
    const tl::TrackTask& t = (*plan)[i];
    Check(store.RunInTransaction([&]() -> tl::Status {
      for (tl::PoseSource s : {tl::PoseSource::kTrackedForward, tl::PoseSource::kTrackedBackward,
                               tl::PoseSource::kFused, tl::PoseSource::kInterpolated}) {
        auto removed = store.DeleteFramePoses(seq.id, t.first, t.last, s);
        if (!removed.ok()) return removed.status();
      }
      if (tl::Status s = store.WriteFramePoses(seq.id, task_rows[i], "track"); !s.ok()) return s;
      if (!task_arrivals[i].empty()) {
        if (tl::Status s = store.WriteTrackArrivals(seq.id, task_arrivals[i]); !s.ok()) return s;
      }
      return store.SetSetting(tl::TrackSignatureKey(seq.id, t), signatures[i]);
    }), "track write");
    written += static_cast<int64_t>(task_rows[i].size());
  }
  task_rows.clear();
  task_rows.shrink_to_fit();
  phases.push_back(m3.Stop("store writes"));
  if (written != n - static_cast<int64_t>(keys.size())) {
    std::fprintf(stderr, "bench_scale: wrote %lld poses, expected %lld\n", static_cast<long long>(written),
                 static_cast<long long>(n - static_cast<int64_t>(keys.size())));
    return 1;
  }

  // 4. The anomaly check without the twin file (centroid at the origin): samples, detectors, flags replaced.
  Meter m4;
  auto samples = tl::LoadPoseSamples(store, seq);
  Check(samples.status(), "samples");
  auto camera = tl::CameraModel::FromK((Eigen::Matrix3d() << 800, 0, 320, 0, 800, 256, 0, 0, 1).finished(), 640, 512);
  Check(camera.status(), "camera");
  std::vector<tl::AnomalyRecord> open;
  for (const tl::AnomalyFlag& f : tl::DetectAnomalies(*samples, Eigen::Vector3d::Zero(), *camera)) {
    tl::AnomalyRecord r;
    r.type = tl::AnomalyTypeName(f.type);
    r.first = f.first;
    r.last = f.last;
    r.severity = f.severity;
    r.value = f.value;
    open.push_back(r);
  }
  Check(store.ReplaceAnomalies(seq.id, open).status(), "replace anomalies");
  samples->clear();
  samples->shrink_to_fit();
  phases.push_back(m4.Stop("anomaly check"));

  // Reviewed flags at a fixed density (open, accepted, excluded in turn), which the exports must honour.
  std::vector<tl::AnomalyRecord> flags;
  for (int64_t f = flag_every / 2; f + 20 < n; f += flag_every) {
    tl::AnomalyRecord a;
    a.type = "abrupt_translation";
    a.first = f;
    a.last = f + 19;
    a.severity = 2;
    flags.push_back(a);
  }
  auto ids = store.AddAnomalies(seq.id, flags);
  Check(ids.status(), "add anomalies");
  for (size_t i = 0; i < ids->size(); ++i) {
    if (i % 3 == 0) continue;
    Check(store.ReviewAnomaly((*ids)[i], i % 3 == 1 ? tl::ReviewState::kAccepted : tl::ReviewState::kExcluded, ""),
          "review");
  }

  // 5. `twinlabel poses export`: every pose and keyframe as pose-track JSON.
  Meter m5;
  auto track = tl::ExportPoseTrack(store, seq, tl::PoseSelection::kAll);
  Check(track.status(), "pose export");
  const size_t exported = track->frames.size();
  Check(tl::WritePoseTrack((dir / "poses.json").string(), *track), "pose export write");
  *track = tl::PoseTrack{};
  phases.push_back(m5.Stop("poses export"));
  if (exported != static_cast<size_t>(n)) {
    std::fprintf(stderr, "bench_scale: exported %zu poses of %lld\n", exported, static_cast<long long>(n));
    return 1;
  }

  // 6. `twinlabel export --format csv` (poses.csv and the pose-track JSON, flags honoured).
  Meter m6;
  tl::DatasetExportOptions csv;
  csv.format = tl::ExportFormat::kCsv;
  csv.out_dir = (dir / "csv").string();
  tl::Job job("csv");
  auto result = tl::ExportDataset(store, csv, job);
  Check(result.status(), "csv export");
  phases.push_back(m6.Stop("csv export"));

  double hwm = 0;
  for (const Phase& p : phases) {
    std::fprintf(out, "%s\t%.6f\t%.6f\t%.1f\n", p.name, p.cpu_s, p.wall_s, p.peak_mib);
    hwm = std::max(hwm, p.hwm_mib);
  }
  std::fprintf(out, "peak\t%.1f\t0\t0\n", hwm);
  std::fprintf(out, "csv rows\t%lld\t%lld\t%lld\n", static_cast<long long>(result->frames_written),
               static_cast<long long>(result->frames_excluded_flagged),
               static_cast<long long>(result->frames_excluded_review));
  created->reset();
  fs::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int64_t> sizes;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--flag-every" && i + 1 < argc) flag_every = std::max<int64_t>(21, std::atoll(argv[++i]));
    else sizes.push_back(std::atoll(argv[i]));
  }
  if (sizes.empty()) sizes = {3000, 30000, 300000};
  struct Row {
    int64_t n;
    std::vector<std::string> names;
    std::vector<double> cpu, wall, peak;
    std::string csv;
    double max_rss_mib = 0;
  };
  std::vector<Row> rows;
  for (int64_t n : sizes) {
    int fds[2];
    if (::pipe(fds) != 0) return 1;
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      FILE* out = ::fdopen(fds[1], "w");
      const int rc = RunOne(n, out);
      std::fclose(out);
      std::_Exit(rc);
    }
    ::close(fds[1]);
    FILE* in = ::fdopen(fds[0], "r");
    Row row;
    row.n = n;
    char name[64];
    double c, w, p;
    char line[256];
    while (std::fgets(line, sizeof line, in)) {
      if (std::sscanf(line, "%63[^\t]\t%lf\t%lf\t%lf", name, &c, &w, &p) != 4) continue;
      if (std::string(name) == "peak") {
        row.max_rss_mib = c;
        continue;
      }
      if (std::string(name) == "csv rows") {
        row.csv = std::to_string(static_cast<long long>(c)) + " rows, " + std::to_string(static_cast<long long>(w)) +
                  " under open flags, " + std::to_string(static_cast<long long>(p)) + " excluded";
        continue;
      }
      row.names.push_back(name);
      row.cpu.push_back(c);
      row.wall.push_back(w);
      row.peak.push_back(p);
    }
    std::fclose(in);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "bench_scale: the run for %lld frames failed\n", static_cast<long long>(n));
      return 1;
    }
    rows.push_back(row);
  }
  std::printf("bench_scale: keyframe every %lld frames, a reviewed flag every %lld; CPU us per frame (x the "
              "smallest N; 1 = linear), wall s, phase peak memory above its start (MiB)\n",
              static_cast<long long>(kKeyframeEvery), static_cast<long long>(flag_every));
  const Row& base = rows.front();
  for (size_t k = 0; k < base.names.size(); ++k) {
    std::printf("  %-16s", base.names[k].c_str());
    for (const Row& r : rows) {
      const double per = 1e6 * r.cpu[k] / static_cast<double>(r.n);
      const double base_per = 1e6 * base.cpu[k] / static_cast<double>(base.n);
      std::printf(" | N=%-7lld %8.2f us (x%.2f) %7.2f s %7.1f MiB", static_cast<long long>(r.n), per,
                  base_per > 0 ? per / base_per : 0.0, r.wall[k], r.peak[k]);
    }
    std::printf("\n");
  }
  for (const Row& r : rows)
    std::printf("  N=%-7lld peak RSS of the run %.0f MiB; csv: %s\n", static_cast<long long>(r.n), r.max_rss_mib,
                r.csv.c_str());
  return 0;
}
