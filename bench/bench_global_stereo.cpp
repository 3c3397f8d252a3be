// Global registration (no initial pose) of the twin onto stereo clouds of the synthetic stereo scene (4.5 mm
// baseline, rendered in memory), as the Register tab does it: the cloud is reconstructed inside the twin's region
// at a working pose 5 mm / 5 deg off the truth, then the twin is registered onto it globally. Per frame it prints
// the error against the ground truth, the fitness of the answer and of the truth, and the time; the summary gives
// the success rate (within 5 mm at the organ and 5 deg) of the preview's pipeline against plain RegisterGlobal on
// the same clouds in the same run.
// Usage: bench_global_stereo [--seeds N (4)] [--frames F (3 per seed)] [--size WxH (640x512)] [--voxel MM (0 = auto)]
//        [--link MM (cluster link, 2; 0 = no cleaning)] [--hypotheses N (6)] [--verbose]
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/global_registration.h"
#include "tracking/registration_metrics.h"
#include "tracking/stereo_registration.h"
#include "tracking/twin_cloud_registration.h"

namespace tl = twinlabel;
using Clock = std::chrono::steady_clock;

namespace {

double Ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Tally {
  int ok = 0, reported_ok = 0, false_ok = 0, runs = 0, errors = 0;
  std::vector<double> ms;
  double Median() {
    std::sort(ms.begin(), ms.end());
    return ms.empty() ? 0 : ms[ms.size() / 2];
  }
};

}  // namespace

int main(int argc, char** argv) {
  int seeds = 4, frames_per_seed = 3, width = 640, height = 512;
  bool verbose = false;
  tl::TwinCloudGlobalOptions options;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--verbose")) verbose = true;
    else if (has_value && !std::strcmp(argv[i], "--seeds")) seeds = std::atoi(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--voxel")) options.global.voxel_mm = std::atof(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--link")) options.cluster_link_mm = std::atof(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--hypotheses")) options.hypotheses = std::atoi(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--frames")) frames_per_seed = std::atoi(argv[++i]);
    else if (has_value && !std::strcmp(argv[i], "--size")) std::sscanf(argv[++i], "%dx%d", &width, &height);
  }
  Tally plain, preview;
  for (int seed = 1; seed <= seeds; ++seed) {
    tl::SynthSceneOptions so;
    so.preset = tl::SynthPreset::kStereo;
    so.num_frames = 40;
    so.width = width;
    so.height = height;
    so.seed = static_cast<uint32_t>(seed);
    const tl::SynthScene scene = tl::MakeSynthScene(so);
    tl::SynthRenderer renderer(scene);
    const tl::Calibration calibration = scene.MakeCalibration();
    const tl::PatientTwin& twin = scene.kidney.twin;
    const tl::TriangleMesh& kidney =
        twin.structures[static_cast<size_t>(twin.FindRole(tl::StructureRole::kParenchyma))].mesh;
    for (int f = 0; f < frames_per_seed; ++f) {
      const int frame = 3 + f * 13;
      const tl::Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
      const tl::Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized())),
                             Eigen::Vector3d(3, -4, 0));
      const tl::Rigid3 working = truth * delta;
      const tl::SynthFrame left = renderer.Render(frame, tl::SynthView::kLeft);
      const tl::SynthFrame right = renderer.Render(frame, tl::SynthView::kRight);
      auto cloud = tl::ComputeTwinStereoCloud(left.bgr, right.bgr, calibration, twin, working, {},
                                              tl::StereoRegistrationOptions());
      if (!cloud.ok()) {
        std::printf("seed %d frame %d: no cloud: %s\n", seed, frame, cloud.status().message().c_str());
        continue;
      }
      // How much of the cloud lies on the twin at the truth (the rest is background of the dilated region or noise).
      std::vector<Eigen::Vector3d> samples, normals;
      tl::SampleTwinSurface(twin, {}, 20000, &samples, &normals);
      std::vector<Eigen::Vector3d> in_twin;
      for (const auto& p : samples) in_twin.push_back(truth * p);
      const tl::SurfaceFit on_twin = tl::FitToSurface(cloud->points, tl::Point3Tree(in_twin), tl::Rigid3::Identity(), 3.0);
      if (verbose) {
        // Where the cloud comes from: the twin's pixels (by the rendered labels) or the background, and how far its
        // depths are from the rendered ones there.
        std::vector<double> err_twin, err_bg;
        for (const auto& p : cloud->points) {
          const Eigen::Vector2d uv = scene.camera.Project(p);
          const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
          if (u < 0 || v < 0 || u >= left.depth.cols || v >= left.depth.rows) continue;
          const float z = left.depth.at<float>(v, u);
          if (!std::isfinite(z)) continue;
          (left.labels.at<int16_t>(v, u) >= 0 ? err_twin : err_bg).push_back(std::abs(p.z() - z));
        }
        std::sort(err_twin.begin(), err_twin.end());
        std::sort(err_bg.begin(), err_bg.end());
        auto q = [](const std::vector<double>& e, double f) { return e.empty() ? 0.0 : e[static_cast<size_t>(f * (e.size() - 1))]; };
        std::printf("seed %d frame %2d cloud: %zu on twin pixels (|dz| median %.2f, 90%% %.2f mm), %zu on background "
                    "(median %.2f, 90%% %.2f mm)\n",
                    seed, frame, err_twin.size(), q(err_twin, 0.5), q(err_twin, 0.9), err_bg.size(), q(err_bg, 0.5),
                    q(err_bg, 0.9));
      }
      auto judge = [&](const tl::Rigid3& estimate) {
        const double mve = tl::MeanVertexError(kidney, estimate, truth);
        const double deg = tl::RotationDistance(estimate, truth) * 180 / M_PI;
        return std::make_pair(mve, deg);
      };

      // Plain RegisterGlobal, the preview's pipeline before issue 10's fix.
      {
        auto t0 = Clock::now();
        tl::GlobalRegistrationOptions plain_options;
        plain_options.voxel_mm = options.global.voxel_mm;
        auto r = tl::RegisterGlobal(samples, cloud->points, plain_options);
        plain.ms.push_back(Ms(t0));
        ++plain.runs;
        if (!r.ok()) {
          ++plain.errors;
        } else {
          const auto [mve, deg] = judge(r->target_from_source);
          const bool ok = mve < 5 && deg < 5;
          plain.ok += ok;
          // The search's own score (cloud -> twin within its refine distance) at its answer and at the truth: a
          // search failure when the truth scores higher, an ambiguity of the score when it does not.
          const tl::Point3Tree twin_tree(samples);
          const double reach = tl::GlobalRegistrationOptions().refine_voxels * r->voxel_mm;
          const tl::SurfaceFit at_answer = tl::FitToSurface(cloud->points, twin_tree, r->target_from_source.Inverse(), reach);
          const tl::SurfaceFit at_truth = tl::FitToSurface(cloud->points, twin_tree, truth.Inverse(), reach);
          if (verbose || !ok)
            std::printf("seed %d frame %2d plain  : %6.1f mm %6.1f deg  fitness %.2f rmse %.2f voxel %.1f, %zu/%zu "
                        "inliers (%zu src / %zu dst samples), %.0f ms; cloud on twin within %.1f mm: answer %.2f "
                        "(rmse %.2f), truth %.2f (rmse %.2f)\n",
                        seed, frame, mve, deg, r->fitness, r->rmse, r->voxel_mm, r->ransac_inliers,
                        r->correspondences, r->source_samples, r->target_samples, plain.ms.back(), reach,
                        at_answer.fitness, at_answer.rmse, at_truth.fitness, at_truth.rmse);
        }
      }
      {
        auto t0 = Clock::now();
        auto r = tl::RegisterTwinToCloudGlobal(cloud->points, twin, options);
        preview.ms.push_back(Ms(t0));
        ++preview.runs;
        if (!r.ok()) {
          ++preview.errors;
          std::printf("seed %d frame %2d preview: error: %s\n", seed, frame, r.status().message().c_str());
        } else {
          const auto [mve, deg] = judge(r->cam_from_twin);
          const bool ok = mve < 5 && deg < 5;
          preview.ok += ok;
          preview.reported_ok += r->trusted;
          preview.false_ok += r->trusted && !ok;
          const auto [tmve, tdeg] = judge(r->cam_from_twin);
          (void)tmve, (void)tdeg;
          if (verbose || !ok || !r->trusted)
            std::printf("seed %d frame %2d preview: %6.1f mm %6.1f deg  %s; cloud %zu points, %zu of %zu voxels kept, on twin at the "
                        "truth %.2f; visible fitness %.2f (runner-up %.2f, truth %.2f), rmse %.2f, voxel %.1f, %d judged, %.0f ms (clean %.0f, search %.0f, judge %.0f)\n",
                        seed, frame, mve, deg, r->trusted ? "trusted" : "REPORTED FAILED", cloud->points.size(),
                        r->cloud_voxels_kept, r->cloud_voxels, on_twin.fitness, r->visible_fitness,
                        r->runner_up_fitness, tl::VisibleFitness(cloud->points, twin, truth, tl::TwinCloudGlobalOptions()),
                        r->rmse, r->voxel_mm, r->hypotheses_judged, preview.ms.back(), r->clean_ms,
                        r->search_ms, r->judge_ms);
        }
      }
    }
  }
  auto line = [](const char* name, Tally& t) {
    std::printf("%-28s success %2d/%2d (%3.0f %%), %d errors, median %6.0f ms\n", name, t.ok, t.runs,
                t.runs ? 100.0 * t.ok / t.runs : 0.0, t.errors, t.Median());
  };
  line("RegisterGlobal on the cloud:", plain);
  line("RegisterTwinToCloudGlobal:", preview);
  std::printf("preview: %d reported trusted, %d of them wrong (> 5 mm or 5 deg)\n", preview.reported_ok,
              preview.false_ok);
  return 0;
}
