// Point-to-plane ICP against Open3D 0.16 on the same clouds: a partial view of the prototype kidney (about 10k
// points, 0.1 mm noise, 5 deg / 5 mm off) onto 20k samples of the whole kidney with the same target normals, the same
// correspondence distance and iteration cap, from the identity. Both clouds go through PLY (float) so both sides read
// identical points; Open3D runs in bench/open3d_icp.py under /usr/bin/python3, once single-threaded and once with
// OpenMP's default threads. Goal (issue 10): >= 1.5x faster, RMSE within 1 %.
// Usage: bench_icp [--iterations N (30)] [--max-distance MM (5)] [--repeats R (7)] [--seed S] [--script PATH]
//        [--keep DIR (write the clouds and results there)] [--ours-only (no Open3D, one thread: for profilers)]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <ctime>
#include <unistd.h>
#include <vector>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "tests/tracking/partial_surface.h"
#include "tracking/icp.h"
#include "tracking/point_kdtree.h"
#include "tracking/registration_metrics.h"

namespace tl = twinlabel;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Inlier RMSE and fitness of source under a pose, the same way for both results (nearest target within max_d).
std::pair<double, double> Evaluate(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                   const tl::Rigid3& target_from_source, double max_d) {
  const tl::SurfaceFit fit = tl::FitToSurface(source, tl::Point3Tree(target), target_from_source, max_d);
  return {fit.rmse, fit.fitness};
}

// The clouds as PLY reads them back (float positions), so that both sides register identical points.
std::vector<Eigen::Vector3d> AsFloat(const std::vector<Eigen::Vector3d>& v) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : v) out.push_back(p.cast<float>().cast<double>());
  return out;
}

struct Open3dRun {
  bool ok = false;
  double ms = 0, rmse = 0, fitness = 0;
  tl::Rigid3 target_from_source;
};

Open3dRun RunOpen3d(const std::string& script, const fs::path& dir, double max_d, int iterations, int repeats,
                    bool fixed, int threads) {
  const fs::path out = dir / ("open3d_" + std::string(fixed ? "fixed" : "default") + "_" + std::to_string(threads) + ".json");
  std::string cmd = threads > 0 ? "OMP_NUM_THREADS=" + std::to_string(threads) + " " : "";
  cmd += "/usr/bin/python3 '" + script + "' '" + (dir / "source.ply").string() + "' '" + (dir / "target.ply").string() +
         "' --max-distance " + std::to_string(max_d) + " --iterations " + std::to_string(iterations) + " --repeats " +
         std::to_string(repeats) + (fixed ? " --fixed" : "") + " --out '" + out.string() + "'";
  Open3dRun run;
  if (std::system(cmd.c_str()) != 0) return run;
  std::ifstream in(out);
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded()) return run;
  run.ms = Median(doc["ms"].get<std::vector<double>>());
  run.rmse = doc["rmse"].get<double>();
  run.fitness = doc["fitness"].get<double>();
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = doc["transformation"][r][c].get<double>();
  run.target_from_source = tl::Rigid3::FromMatrix4(m);
  run.ok = true;
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 30, repeats = 7;
  bool ours_only = false;  // profiling (valgrind, perf): our ICP on one thread only, no Open3D
  double max_d = 5.0;
  uint32_t seed = 7;
  std::string script = std::string(TWINLABEL_BENCH_DIR) + "/open3d_icp.py", keep;
  for (int i = 1; i < argc; ++i) {
    const bool v = i + 1 < argc;
    if (v && !std::strcmp(argv[i], "--iterations")) iterations = std::atoi(argv[++i]);
    else if (v && !std::strcmp(argv[i], "--max-distance")) max_d = std::atof(argv[++i]);
    else if (v && !std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[++i]);
    else if (v && !std::strcmp(argv[i], "--seed")) seed = static_cast<uint32_t>(std::atoi(argv[++i]));
    else if (v && !std::strcmp(argv[i], "--script")) script = argv[++i];
    else if (v && !std::strcmp(argv[i], "--keep")) keep = argv[++i];
    else if (!std::strcmp(argv[i], "--ours-only")) ours_only = true;
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  const fs::path dir = keep.empty() ? fs::temp_directory_path() / ("bench_icp_" + std::to_string(::getpid())) : fs::path(keep);
  fs::create_directories(dir);

  const tl::TriangleMesh kidney = tl::MakePrototypeKidney().structures.at(0).mesh;
  const std::vector<Eigen::Vector3d> target = AsFloat(kidney.SamplePoints(20000, 11));
  std::vector<Eigen::Vector3d> normals = tl::EstimateNormals(target);
  for (auto& n : normals) n = n.cast<float>().cast<double>().normalized();
  std::mt19937 rng(seed);
  const tl::Rigid3 truth(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d(1, 2, -1).normalized())),
                         Eigen::Vector3d(3, -4, 0));  // target_from_source
  const std::vector<Eigen::Vector3d> source = AsFloat(tl::testing::PartialView(
      kidney, 20000, 12, tl::testing::RandomDirection(rng), truth.Inverse(), 0.1, 0.1));
  tl::TriangleMesh src_mesh, dst_mesh;
  for (const auto& p : source) src_mesh.positions.push_back(p.cast<float>());
  for (size_t i = 0; i < target.size(); ++i) {
    dst_mesh.positions.push_back(target[i].cast<float>());
    dst_mesh.normals.push_back(normals[i].cast<float>());
  }
  if (!tl::SavePly((dir / "source.ply").string(), src_mesh).ok() || !tl::SavePly((dir / "target.ply").string(), dst_mesh).ok()) {
    std::fprintf(stderr, "cannot write the clouds to %s\n", dir.string().c_str());
    return 1;
  }
  std::printf("bench_icp: %zu source points onto %zu target points, max distance %.1f mm, cap %d iterations, %d repeats\n",
              source.size(), target.size(), max_d, iterations, repeats);

  for (bool fixed : {true, false}) {
    std::printf("\n[%s]\n", fixed ? "fixed iterations" : "default convergence");
    // Each side once on one thread and once with its default threads (ours: a pool of all cores), compared in pairs.
    for (int threads : {1, 0}) {
      if (ours_only && threads != 1) continue;
      const char* label = threads == 1 ? "1 thread" : "default threads";
      tl::IcpOptions o;
      o.method = tl::IcpMethod::kPointToPlane;
      o.max_correspondence_mm = max_d;
      o.max_iterations = iterations;
      o.threads = threads;
      if (fixed) o.min_rotation_step = o.min_translation_step = 0;  // run the whole cap, as Open3D with thresholds 0
      std::vector<double> ms, cpu_ms;
      tl::IcpResult ours;
      for (int r = 0; r < repeats; ++r) {
        const auto t0 = Clock::now();
        const double c0 = ThreadCpuMs();
        auto res = tl::RegisterIcp(source, target, tl::Rigid3::Identity(), o, normals);
        cpu_ms.push_back(ThreadCpuMs() - c0);
        ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (!res.ok()) {
          std::fprintf(stderr, "our ICP failed: %s\n", res.status().message().c_str());
          return 1;
        }
        ours = *res;
      }
      const double our_ms = Median(ms);
      const auto our_eval = Evaluate(source, target, ours.target_from_source, max_d);
      // On one thread the CPU time of the calling thread is the work itself, whatever else the machine runs.
      char cpu[48] = "";
      if (threads == 1) std::snprintf(cpu, sizeof(cpu), " (CPU %.2f ms)", Median(cpu_ms));
      std::printf("  ours (%s): %.2f ms%s, %d iterations, rmse %.4f mm, fitness %.4f, error %.3f deg %.3f mm\n", label,
                  our_ms, cpu, ours.iterations, ours.rmse, ours.fitness,
                  tl::RotationDistance(ours.target_from_source, truth) * 180 / M_PI,
                  tl::TranslationDistance(ours.target_from_source, truth));
      if (ours_only) continue;
      const Open3dRun o3d = RunOpen3d(script, dir, max_d, iterations, repeats, fixed, threads);
      if (!o3d.ok) {
        std::printf("  open3d (%s): failed to run %s with /usr/bin/python3 (python3-open3d installed?)\n", label,
                    script.c_str());
        continue;
      }
      const auto o3d_eval = Evaluate(source, target, o3d.target_from_source, max_d);
      std::printf("  open3d (%s): %.2f ms, rmse %.4f mm, fitness %.4f, error %.3f deg %.3f mm\n", label, o3d.ms,
                  o3d.rmse, o3d.fitness, tl::RotationDistance(o3d.target_from_source, truth) * 180 / M_PI,
                  tl::TranslationDistance(o3d.target_from_source, truth));
      std::printf("  ratio open3d / ours (%s): %.2fx time (goal >= 1.5); rmse difference %+.3f %% (reported), "
                  "%+.3f %% (same evaluation)\n",
                  label, o3d.ms / our_ms, 100.0 * (ours.rmse - o3d.rmse) / o3d.rmse,
                  100.0 * (our_eval.first - o3d_eval.first) / o3d_eval.first);
    }
  }
  if (keep.empty()) fs::remove_all(dir);
  return 0;
}
