// Project store throughput: write then read all poses of a 300,000-frame sequence, against two references run
// in the same process: a bare SELECT loop over the same table (no records built) and a flat binary file. Also
// the GUI's open (store, keyframes, every pose into Session's maps), the timeline's per-draw reads
// (ui/timeline_panel.cpp), whether reads stay linear (a tenth of the frames), and the peak memory.
// Usage: bench_store [FRAMES] [REPEATS]
#include <sqlite3.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "labelling/project_store.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

// CPU seconds of this thread: on a shared, overloaded machine this is a steadier figure than wall time.
double CpuNow() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall and CPU seconds since construction.
struct Timer {
  Clock::time_point wall0 = Clock::now();
  double cpu0 = CpuNow();
};

// Wall and CPU times of repeated runs of one phase.
struct Samples {
  std::vector<double> wall, cpu;
  void Add(const Timer& t) {
    cpu.push_back(CpuNow() - t.cpu0);
    wall.push_back(std::chrono::duration<double>(Clock::now() - t.wall0).count());
  }
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace twinlabel;
  const int64_t frames = argc > 1 ? std::stoll(argv[1]) : 300000;
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 5;
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_bench_store_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "bench.twinlabel").string();

  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<FramePose> poses(static_cast<size_t>(frames));
  for (int64_t i = 0; i < frames; ++i) {
    FramePose& p = poses[static_cast<size_t>(i)];
    p.frame = i;
    p.cam_from_twin = Rigid3(Eigen::Quaterniond(1, 0.1 * n(rng), 0.1 * n(rng), 0.1 * n(rng)),
                             Eigen::Vector3d(n(rng), n(rng), 150 + n(rng)));
    p.source = i % 3 == 0 ? PoseSource::kFused : PoseSource::kTrackedForward;
    p.quality.inliers = 80 + i % 50;
    p.quality.inlier_ratio = 0.8;
    p.quality.reprojection_px = 0.7;
    p.quality.visible_fraction = 0.6;
    p.quality.confidence = 0.9;
  }

  auto store = ProjectStore::Create(path);
  if (!store.ok()) {
    std::fprintf(stderr, "%s\n", store.status().message().c_str());
    return 1;
  }
  SequenceRecord seq;
  seq.video_path = "bench.mp4";
  seq.frame_count = frames;
  const int64_t seq_id = *(*store)->AddSequence(seq);

  // Store write: one bulk transaction (first write inserts, later ones replace every row).
  Samples write, read, bare, flat_write, flat_read;
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    Status s = (*store)->WriteFramePoses(seq_id, poses);
    write.Add(t0);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      return 1;
    }
  }
  size_t checksum_rows = 0;
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    auto back = (*store)->ReadFramePoses(seq_id);
    read.Add(t0);
    if (!back.ok() || back->size() != poses.size()) {
      std::fprintf(stderr, "read failed\n");
      return 1;
    }
    checksum_rows += back->size();
  }

  // Keyframes every 1000 frames, then the GUI's open: a new connection, the sequences, keyframes and every pose
  // into the std::maps Session keeps.
  for (int64_t f = 0; f < frames; f += 1000) {
    KeyframeRecord k;
    k.sequence_id = seq_id;
    k.frame = f;
    k.cam_from_twin = poses[static_cast<size_t>(f)].cam_from_twin;
    if (twinlabel::Status s = (*store)->PutKeyframe(k); !s.ok()) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      std::exit(1);
    }
  }
  Samples open_gui, tenth, timeline;
  std::map<int64_t, KeyframeRecord> key_map;
  std::map<int64_t, FramePose> pose_map;
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    auto gui = ProjectStore::Open(path);
    auto sequences = (*gui)->ListSequences();
    auto keys = (*gui)->ListKeyframes(seq_id);
    auto all = (*gui)->ReadFramePoses(seq_id);
    key_map.clear();
    pose_map.clear();
    for (KeyframeRecord& k : *keys) key_map[k.frame] = std::move(k);
    for (FramePose& p : *all) pose_map[p.frame] = std::move(p);
    open_gui.Add(t0);
    if (!sequences.ok() || pose_map.size() != poses.size()) {
      std::fprintf(stderr, "GUI open failed\n");
      return 1;
    }
  }
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    auto part = (*store)->ReadFramePoses(seq_id, frames / 2, frames / 2 + frames / 10 - 1);
    tenth.Add(t0);
    checksum_rows += part.ok() ? part->size() : 0;
  }
  // The timeline over the whole sequence at 1920 px: per column, the first keyframe and first pose in its range.
  const int64_t width = 1920;
  int64_t covered = 0;
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    for (int draw = 0; draw < 100; ++draw) {
      for (int64_t px = 0; px < width; ++px) {
        const int64_t a = px * frames / width, b = std::max(a, (px + 1) * frames / width - 1);
        auto k = key_map.lower_bound(a);
        if (k != key_map.end() && k->first <= b) ++covered;
        else if (auto p = pose_map.lower_bound(a); p != pose_map.end() && p->first <= b) ++covered;
      }
    }
    timeline.Add(t0);
  }

  // Reference 1: a bare SELECT loop over the same rows and columns, without building records.
  sqlite3* raw = nullptr;
  sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  double sink = 0;
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(raw,
                       "SELECT frame, qw, qx, qy, qz, tx, ty, tz, source, inliers, inlier_ratio, reprojection_px, "
                       "visible_fraction, confidence FROM frame_poses WHERE sequence_id = ? ORDER BY frame",
                       -1, &stmt, nullptr);
    sqlite3_bind_int64(stmt, 1, seq_id);
    while (sqlite3_step(stmt) == SQLITE_ROW)
      for (int c = 0; c < 14; ++c) sink += sqlite3_column_double(stmt, c);
    sqlite3_finalize(stmt);
    bare.Add(t0);
  }
  sqlite3_close(raw);

  // Reference 2: the same numbers as a flat binary file (14 doubles per frame), written with fsync like a commit.
  const std::string flat = (dir / "poses.bin").string();
  std::vector<double> buffer(static_cast<size_t>(frames) * 14);
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    for (size_t i = 0; i < poses.size(); ++i) {
      const FramePose& p = poses[i];
      double* row = &buffer[i * 14];
      const Eigen::Quaterniond& q = p.cam_from_twin.rotation;
      const Eigen::Vector3d& t = p.cam_from_twin.translation;
      const double values[14] = {double(p.frame), q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z(),
                                 double(p.source), double(p.quality.inliers), p.quality.inlier_ratio,
                                 p.quality.reprojection_px, p.quality.visible_fraction, p.quality.confidence};
      std::copy(values, values + 14, row);
    }
    FILE* f = std::fopen(flat.c_str(), "wb");
    std::fwrite(buffer.data(), sizeof(double), buffer.size(), f);
    std::fflush(f);
    ::fsync(fileno(f));
    std::fclose(f);
    flat_write.Add(t0);
  }
  for (int r = 0; r < repeats; ++r) {
    Timer t0;
    std::vector<double> in(buffer.size());
    FILE* f = std::fopen(flat.c_str(), "rb");
    const size_t got = std::fread(in.data(), sizeof(double), in.size(), f);
    std::fclose(f);
    std::vector<FramePose> back(got / 14);
    for (size_t i = 0; i < back.size(); ++i) {
      const double* row = &in[i * 14];
      back[i].frame = static_cast<int64_t>(row[0]);
      back[i].cam_from_twin.rotation = Eigen::Quaterniond(row[1], row[2], row[3], row[4]);
      back[i].cam_from_twin.translation = Eigen::Vector3d(row[5], row[6], row[7]);
      back[i].source = static_cast<PoseSource>(static_cast<int>(row[8]));
      back[i].quality.inliers = static_cast<int64_t>(row[9]);
      back[i].quality.inlier_ratio = row[10];
      back[i].quality.reprojection_px = row[11];
      back[i].quality.visible_fraction = row[12];
      back[i].quality.confidence = row[13];
    }
    flat_read.Add(t0);
    sink += static_cast<double>(back.size());
  }

  const double w = Median(write.wall), rd = Median(read.wall), bw = Median(bare.wall);
  const double fw = Median(flat_write.wall), fr = Median(flat_read.wall);
  const double cw = Median(write.cpu), cr = Median(read.cpu), cb = Median(bare.cpu);
  const double cfw = Median(flat_write.cpu), cfr = Median(flat_read.cpu);
  std::printf("bench_store: %lld frames, median of %d runs (sink %.3g, rows %zu); seconds wall / cpu\n",
              static_cast<long long>(frames), repeats, sink, checksum_rows);
  std::printf("  store write (one transaction) : %7.3f / %7.3f s  (cpu %.2f x flat-file write)\n", w, cw, cw / cfw);
  std::printf("  store read (FramePose records): %7.3f / %7.3f s  (cpu %.2f x bare SELECT loop, %.2f x flat-file "
              "read)\n", rd, cr, cr / cb, cr / cfr);
  std::printf("  reference bare SELECT loop    : %7.3f / %7.3f s\n", bw, cb);
  std::printf("  reference flat-file write     : %7.3f / %7.3f s\n", fw, cfw);
  std::printf("  reference flat-file read      : %7.3f / %7.3f s\n", fr, cfr);
  std::printf("  target read < 0.5 s           : wall %s, cpu %s\n", rd < 0.5 ? "met" : "NOT met",
              cr < 0.5 ? "met" : "NOT met");
  const double og = Median(open_gui.wall), cog = Median(open_gui.cpu), ct = Median(tenth.cpu);
  const double draw_ms = 1e3 * Median(timeline.cpu) / 100;
  std::printf("  GUI open (store, keyframes, poses into maps): %7.3f / %7.3f s  (cpu %.2f x bare SELECT loop); "
              "target < 1 s: wall %s, cpu %s\n", og, cog, cog / cb, og < 1.0 ? "met" : "NOT met",
              cog < 1.0 ? "met" : "NOT met");
  std::printf("  read of a tenth of the frames : cpu %.2f x a tenth of the full read (1 = linear)\n", ct / (cr / 10));
  std::printf("  timeline reads per draw (1920 px): %.3f ms cpu = %.3f of a 60 fps frame (covered %lld)\n", draw_ms,
              draw_ms / (1e3 / 60.0), static_cast<long long>(covered / (100 * repeats)));
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("  peak RSS                      : %.0f MiB (poses vector + maps + SQLite cache)\n",
              usage.ru_maxrss / 1024.0);
  std::error_code ec;
  const double wal_bytes = fs::exists(path + "-wal", ec) ? static_cast<double>(fs::file_size(path + "-wal")) : 0.0;
  std::printf("  project file + WAL size       : %.1f MB\n",
              (static_cast<double>(fs::file_size(path)) + wal_bytes) / 1e6);
  store->reset();
  fs::remove_all(dir);
  return 0;
}
