// Global registration (FPFH + RANSAC + point-to-plane ICP) of partial kidney surfaces (~10k points, half the
// organ seen from a random direction, 0.1 mm noise) onto the full prototype kidney (10k points) from uniformly
// random rotations, against plain point-to-plane ICP from the identity on the same inputs in the same run.
// Goal (issue 10): >= 95 % success, < 1 s per registration. Success: within 3 degrees and 3 mm of the truth.
// Usage: bench_global_registration [--starts N] [--seed S] [--mesh PATH (mm; default: the prototype kidney)]
//        [--noise MM (0.1)] [--facing COS (0.1: keep samples whose normal is within acos(COS) of facing the viewer;
//        larger keeps less)] [--clutter F (add F x the view's points as uniform outliers around it)]
//        [--reverse (register the full model onto the partial view instead)] [--outlier-neighbours K (6; 0 = off)]
//        [--verbose]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "tests/tracking/partial_surface.h"
#include "tracking/global_registration.h"
#include "tracking/icp.h"

namespace tl = twinlabel;
using Clock = std::chrono::steady_clock;

namespace {

double Ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

bool Success(const tl::Rigid3& estimate, const tl::Rigid3& truth) {
  return tl::RotationDistance(estimate, truth) < 3 * M_PI / 180 && tl::TranslationDistance(estimate, truth) < 3.0;
}

struct Tally {
  int ok = 0, failed_runs = 0;
  std::vector<double> ms;
  double Median() {
    std::sort(ms.begin(), ms.end());
    return ms.empty() ? 0 : ms[ms.size() / 2];
  }
  double Mean() const {
    double s = 0;
    for (double m : ms) s += m;
    return ms.empty() ? 0 : s / static_cast<double>(ms.size());
  }
};

}  // namespace

int main(int argc, char** argv) {
  int starts = 100;
  uint32_t seed = 2024;
  double noise = 0.1, facing = 0.1, clutter = 0.0;
  bool reverse = false, verbose = false;
  int outlier_min_neighbours = tl::GlobalRegistrationOptions().outlier_min_neighbours;
  std::string mesh_path;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--reverse")) reverse = true;
    else if (!std::strcmp(argv[i], "--verbose")) verbose = true;
    else if (has_value && !std::strcmp(argv[i], "--starts")) starts = std::atoi(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--seed")) seed = static_cast<uint32_t>(std::atoi(argv[++i]));
    else if (has_value && !std::strcmp(argv[i], "--noise")) noise = std::atof(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--facing")) facing = std::atof(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--clutter")) clutter = std::atof(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--outlier-neighbours")) outlier_min_neighbours = std::atoi(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--mesh")) mesh_path = argv[++i];
  }
  tl::TriangleMesh kidney;
  if (mesh_path.empty()) {
    kidney = tl::MakePrototypeKidney().structures.at(0).mesh;
  } else {
    auto m = tl::LoadMesh(mesh_path);
    if (!m.ok()) {
      std::fprintf(stderr, "%s\n", m.status().message().c_str());
      return 1;
    }
    kidney = *m;
  }
  const std::vector<Eigen::Vector3d> model = kidney.SamplePoints(10000, 101);
  const std::vector<Eigen::Vector3d> model_normals = tl::EstimateNormals(model);
  std::mt19937 rng(seed);
  Tally global, icp;
  size_t source_points = 0;
  for (int s = 0; s < starts; ++s) {
    const tl::Rigid3 source_from_model = tl::testing::RandomPose(rng, 80);
    auto view = tl::testing::PartialView(kidney, 20000, 500 + static_cast<uint32_t>(s),
                                               tl::testing::RandomDirection(rng), source_from_model, noise, facing);
    tl::testing::AddClutter(&view, clutter, rng);
    source_points += view.size();
    // Partial view onto the model (target = model), or with --reverse the model onto the view.
    const std::vector<Eigen::Vector3d>& source = reverse ? model : view;
    const std::vector<Eigen::Vector3d>& target = reverse ? view : model;
    const std::vector<Eigen::Vector3d> target_normals = reverse ? std::vector<Eigen::Vector3d>{} : model_normals;
    const tl::Rigid3 truth = reverse ? source_from_model : source_from_model.Inverse();

    tl::GlobalRegistrationOptions go;
    go.seed = static_cast<uint32_t>(s + 1);
    go.outlier_min_neighbours = outlier_min_neighbours;
    auto t0 = Clock::now();
    auto g = tl::RegisterGlobal(source, target, go, target_normals);
    global.ms.push_back(Ms(t0));
    if (!g.ok()) ++global.failed_runs;
    else if (Success(g->target_from_source, truth)) ++global.ok;
    else if (verbose) {
      // Search failure (the truth fits better) or ambiguity (the answer fits as well as the truth)?
      tl::IcpOptions at_truth;
      at_truth.max_correspondence_mm = go.refine_voxels * g->voxel_mm;
      auto t = tl::RegisterIcp(source, target, truth, at_truth, target_normals);
      std::printf("  start %d: %.1f deg, %.1f mm off; fitness %.3f rmse %.3f (ICP from the truth: fitness %.3f rmse "
                  "%.3f); %zu finalists, %zu/%zu ransac inliers\n",
                  s, tl::RotationDistance(g->target_from_source, truth) * 180 / M_PI,
                  tl::TranslationDistance(g->target_from_source, truth), g->fitness, g->rmse,
                  t.ok() ? t->fitness : 0.0, t.ok() ? t->rmse : 0.0, g->finalists, g->ransac_inliers,
                  g->correspondences);
    }

    tl::IcpOptions io;
    io.max_correspondence_mm = 10;
    io.multi_scale = true;
    io.max_iterations = 50;
    t0 = Clock::now();
    auto r = tl::RegisterIcp(source, target, tl::Rigid3::Identity(), io, target_normals);
    icp.ms.push_back(Ms(t0));
    if (!r.ok()) ++icp.failed_runs;
    else if (Success(r->target_from_source, truth)) ++icp.ok;
  }
  const double n = starts;
  std::printf("%s, %d random starts, partial view of mean %.0f points (noise %.2f mm, facing > %.2f, clutter %.2f) "
              "%s the 10000-point model\n", mesh_path.empty() ? "prototype kidney" : mesh_path.c_str(), starts,
              source_points / n, noise, facing, clutter, reverse ? "as target of" : "onto");
  std::printf("global (FPFH+RANSAC+ICP): success %5.1f %% (%d/%d, %d errors), median %7.1f ms, mean %7.1f ms\n",
              100.0 * global.ok / n, global.ok, starts, global.failed_runs, global.Median(), global.Mean());
  std::printf("ICP from identity:        success %5.1f %% (%d/%d, %d errors), median %7.1f ms, mean %7.1f ms\n",
              100.0 * icp.ok / n, icp.ok, starts, icp.failed_runs, icp.Median(), icp.Mean());
  std::printf("ratio global / ICP: success x%.1f, median time x%.2f\n",
              icp.ok > 0 ? static_cast<double>(global.ok) / icp.ok : static_cast<double>(global.ok),
              icp.Median() > 0 ? global.Median() / icp.Median() : 0.0);
  std::printf("goal: success >= 95 %% -> %s; median time < 1000 ms -> %s\n", global.ok >= 0.95 * n ? "met" : "NOT met",
              global.Median() < 1000 ? "met" : "NOT met");
  return 0;
}
