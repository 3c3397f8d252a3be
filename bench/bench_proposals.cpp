// Keyframe proposals on held-out synthetic scenes (seeds the tests do not use), scored against the exact ground
// truth: the share of proposals within 1 mm / 2 mm mean vertex error, the grades of those worse than 3 mm (goal:
// none graded high), the share graded high, and the CPU time per proposal at the scene's size (640x512 by
// default). No trained model is involved: the starts are the ground truth perturbed by a learned model's typical
// error (4-7 mm, 3-5 deg, random directions, seeded), and one start in `--far-every` is perturbed 10-16 mm / 8-12
// deg (a network's bad day), so the not-trusted grade is exercised. The reference in the same run is the start
// itself (its error before the chain); with --baseline the previous configuration of the chain (the snap measuring
// edge distances from the mask's outermost pixel centres, rim_offset_px = 0; three translation-first candidates;
// no probe adoption, no escape probes; not trusted from 3 px edge RMS) runs on the same starts in the same process,
// with --without-rescue the default chain without its rescue probes (rescue_probes = 0), and with
// --without-doubtful-polish the default chain leaving doubtful fits unpolished (polish_doubtful = false). Seeds 101-108 (the
// default) and 201-208 were looked at while tuning the chain; 301-316 (--scenes 16 --first-seed 301) were held out.
// Each proposal worse than 1 mm is diagnosed: its edge misfit at the result against the misfit at the ground truth
// (the snap's own measure, at its last search range): a result that fits the edges better than the truth is an
// objective problem (wrong edges win), one that fits them worse is an optimiser problem (a basin). Runs
// single-threaded (cv::setNumThreads(1)).
// Usage: bench_proposals [--scenes N (4)] [--frames-per-scene K (6)] [--first-seed S (101)] [--size WxH (640x512)]
//                        [--far-every M (4)] [--baseline] [--without-rescue] [--without-doubtful-polish] [--verbose]
//                        [--escape-probes N] [--escape-mm MM (mm and deg)] [--max-adoptions N] [--truncate-px PX]
//                        [--rescue-probes N] [--rescue-mm MM (mm and deg)] [--rescue-above MISFIT]
//                        [--rescue-above-rms PX] [--polish-samples N (0 = no polish)] [--polish-range PX]
//                        [--rim-offset-px PX] [--translation-first PX,PX,...|none] (override
//                        the defaults of the "after" configuration, for experiments)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/keyframe_proposal.h"
#include "tracking/registration_metrics.h"
#include "tracking/silhouette_edges.h"

namespace tl = twinlabel;

namespace {

tl::Rigid3 Perturb(const tl::Rigid3& truth, double mm, double deg, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng)), shift(n(rng), n(rng), n(rng));
  const tl::Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())),
                         shift.normalized() * mm);
  return truth * delta;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5))];
}

struct Case {
  uint32_t seed;
  int frame;
  bool far;
  tl::Rigid3 truth, start;
};

struct Config {
  std::string name;
  tl::KeyframeProposalOptions options;
};

// Runs one configuration over every case and prints its figures; returns the number of proposals worse than 3 mm
// graded high.
int RunConfig(const Config& config, const std::vector<Case>& cases, const std::vector<tl::SynthScene>& scenes,
              int first_seed, bool verbose) {
  std::vector<double> before, after, cpu, process_cpu;
  int within_1 = 0, within_2 = 0, worse_3 = 0, worse_3_high = 0, worse_3_untrusted = 0, high = 0, high_within_1 = 0,
      failed = 0, objective = 0, optimiser = 0;
  int grades[3] = {0, 0, 0};
  std::vector<std::unique_ptr<tl::SynthRenderer>> renderers;
  for (const tl::SynthScene& scene : scenes) renderers.push_back(std::make_unique<tl::SynthRenderer>(scene));
  for (const Case& c : cases) {
    const size_t si = c.seed - static_cast<uint32_t>(first_seed);
    const tl::SynthScene& scene = scenes[si];
    const tl::PatientTwin& twin = scene.kidney.twin;
    const tl::TriangleMesh& kidney =
        twin.structures[static_cast<size_t>(twin.FindRole(tl::StructureRole::kParenchyma))].mesh;
    const tl::SynthFrame image = renderers[si]->Render(c.frame);
    const std::clock_t c0 = std::clock();
    auto p = tl::ProposeKeyframe(image.bgr, scene.camera, twin, {{tl::ProposalStartKind::kLearned, c.start}},
                                 config.options);
    const double process_cpu_ms = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double e0 = tl::MeanVertexError(kidney, c.start, c.truth);
    if (!p.ok()) {
      ++failed;
      if (verbose)
        std::printf("  [%s] seed %u frame %d: start %.2f mm, no proposal (%s)\n", config.name.c_str(), c.seed, c.frame,
                    e0, p.status().message().c_str());
      continue;
    }
    const double e = tl::MeanVertexError(kidney, p->cam_from_twin, c.truth);
    before.push_back(e0);
    after.push_back(e);
    cpu.push_back(p->cpu_ms);
    process_cpu.push_back(process_cpu_ms);
    within_1 += e <= 1.0;
    within_2 += e <= 2.0;
    ++grades[static_cast<int>(p->grade)];
    if (p->grade == tl::ProposalGrade::kHigh) ++high, high_within_1 += e <= 1.0;
    if (e > 3.0) {
      ++worse_3;
      worse_3_high += p->grade == tl::ProposalGrade::kHigh;
      worse_3_untrusted += p->grade == tl::ProposalGrade::kNotTrusted;
    }
    // The snap's own measure at the result and at the truth (its last search range).
    const double range = config.options.snap.search_px.back();
    auto misfit_at = [&](const tl::Rigid3& pose) {
      auto m = tl::SilhouetteEdgeMisfitAt(image.bgr, scene.camera, twin, pose, range, config.options.snap);
      return m.ok() ? *m : 0.0;
    };
    const double misfit_end = misfit_at(p->cam_from_twin), misfit_truth = misfit_at(c.truth);
    const char* diagnosis = e <= 1.0 ? "" : misfit_end < misfit_truth ? "objective" : "optimiser";
    if (e > 1.0) ++(misfit_end < misfit_truth ? objective : optimiser);
    if (verbose) {
      const tl::ProposalFigures& f = p->figures;
      std::printf("  [%s] seed %u frame %2d %s: %.2f -> %.2f mm  %-11s conv %d share %.2f rms %.2f misfit %.2f (truth "
                  "%.2f) sigma %.2f spread %.2f snaps %d  %.0f ms  %s\n",
                  config.name.c_str(), c.seed, c.frame, c.far ? "far " : "near", e0, e, tl::ProposalGradeName(p->grade),
                  f.converged, f.matched_share, f.edge_rms_px, misfit_end, misfit_truth, f.weakest_rotation_sigma_deg,
                  f.start_spread_mm, f.snaps, p->cpu_ms, diagnosis);
    }
  }
  const int m = static_cast<int>(after.size());
  std::printf("[%s] %zu starts, %d without a proposal\n", config.name.c_str(), cases.size(), failed);
  if (m == 0) return 1;
  std::printf("  start error (reference): median %.2f mm, p90 %.2f mm\n", Percentile(before, 0.5),
              Percentile(before, 0.9));
  std::printf("  proposal error: median %.2f mm, p90 %.2f mm; within 1 mm %.0f %%, within 2 mm %.0f %%\n",
              Percentile(after, 0.5), Percentile(after, 0.9), 100.0 * within_1 / m, 100.0 * within_2 / m);
  std::printf("  grades: high %d, review %d, not_trusted %d; high within 1 mm %d of %d\n", grades[0], grades[1],
              grades[2], high_within_1, high);
  std::printf("  worse than 3 mm: %d, of them graded high %d (goal 0), not_trusted %d\n", worse_3, worse_3_high,
              worse_3_untrusted);
  std::printf("  worse than 1 mm: %d; edge misfit lower at the result than at the truth (objective) %d, higher "
              "(optimiser) %d\n",
              objective + optimiser, objective, optimiser);
  std::printf("  per proposal: wall median %.0f ms, p90 %.0f ms; CPU (process, all threads) median %.0f ms, "
              "p90 %.0f ms\n",
              Percentile(cpu, 0.5), Percentile(cpu, 0.9), Percentile(process_cpu, 0.5), Percentile(process_cpu, 0.9));
  return worse_3_high;
}

}  // namespace

int main(int argc, char** argv) {
  int scenes = 4, per_scene = 6, far_every = 4, width = 640, height = 512;
  uint32_t first_seed = 101;
  bool verbose = false, baseline = false, without_rescue = false, without_doubtful_polish = false;
  tl::KeyframeProposalOptions tuned;  // the "after" configuration: the defaults unless overridden below
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--scenes") scenes = std::atoi(next());
    else if (a == "--frames-per-scene") per_scene = std::atoi(next());
    else if (a == "--first-seed") first_seed = static_cast<uint32_t>(std::atoi(next()));
    else if (a == "--far-every") far_every = std::atoi(next());
    else if (a == "--size") std::sscanf(next(), "%dx%d", &width, &height);
    else if (a == "--baseline") baseline = true;
    else if (a == "--without-rescue") without_rescue = true;
    else if (a == "--without-doubtful-polish") without_doubtful_polish = true;
    else if (a == "--escape-probes") tuned.escape_probes = std::atoi(next());
    else if (a == "--rescue-probes") tuned.rescue_probes = std::atoi(next());
    else if (a == "--polish-samples") tuned.polish_samples = std::atoi(next());
    else if (a == "--polish-range") tuned.polish_search_px = {4, std::atof(next())};
    else if (a == "--rescue-mm") tuned.rescue_mm = tuned.rescue_deg = std::atof(next());
    else if (a == "--rescue-above") tuned.rescue_above_misfit = std::atof(next());
    else if (a == "--rescue-above-rms") tuned.rescue_above_rms_px = std::atof(next());
    else if (a == "--max-adoptions") tuned.max_adoptions = std::atoi(next());
    else if (a == "--truncate-px") tuned.snap.truncate_px = std::atof(next());
    else if (a == "--escape-mm") tuned.escape_mm = tuned.escape_deg = std::atof(next());
    else if (a == "--translation-first") {  // comma-separated px values, "none" = a single snap per start
      tuned.snap.translation_first_px.clear();
      std::string list = next();
      for (size_t p = 0; list != "none" && p < list.size();) {
        const size_t q = list.find(',', p);
        tuned.snap.translation_first_px.push_back(std::atof(list.substr(p, q - p).c_str()));
        p = q == std::string::npos ? list.size() : q + 1;
      }
    }
    else if (a == "--rim-offset-px") tuned.snap.rim_offset_px = std::atof(next());
    else if (a == "--verbose") verbose = true;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  cv::setNumThreads(1);  // one thread: the process CPU time is the chain's own work
  std::mt19937 rng(first_seed);
  std::uniform_real_distribution<double> near_mm(4, 7), near_deg(3, 5), far_mm(10, 16), far_deg(8, 12);
  std::vector<tl::SynthScene> made;
  std::vector<Case> cases;
  int n = 0;
  for (int s = 0; s < scenes; ++s) {
    tl::SynthSceneOptions so;
    so.num_frames = 60;
    so.seed = first_seed + static_cast<uint32_t>(s);
    so.width = width;
    so.height = height;
    made.push_back(tl::MakeSynthScene(so));
    for (int k = 0; k < per_scene; ++k) {
      const int frame = 5 + k * (so.num_frames - 10) / std::max(1, per_scene - 1);
      const tl::Rigid3 truth = made.back().frames[static_cast<size_t>(frame)].cam_from_twin;
      const bool far = far_every > 0 && (n % far_every) == far_every - 1;
      const tl::Rigid3 start = far ? Perturb(truth, far_mm(rng), far_deg(rng), rng)
                                   : Perturb(truth, near_mm(rng), near_deg(rng), rng);
      ++n;
      cases.push_back({so.seed, frame, far, truth, start});
    }
  }
  std::printf("bench_proposals: %d scenes (seeds %u..%u), %dx%d, %d starts (%d far)\n", scenes, first_seed,
              first_seed + static_cast<uint32_t>(scenes) - 1, width, height, n, far_every > 0 ? n / far_every : 0);
  std::vector<Config> configs;
  if (baseline) {
    Config old{"before", {}};
    old.options.snap.rim_offset_px = 0.0;  // the chain as it was: edge distances from the mask's pixel centres,
    old.options.max_adoptions = 0;         // probes that only verify
    old.options.escape_probes = 0;
    old.options.snap.translation_first_px = tl::ContourSnapOptions().translation_first_px;  // all three candidates
    old.options.grade.untrusted_min_edge_rms_px = 3.0;  // and its grade
    configs.push_back(old);
  }
  if (without_rescue) {  // the chain of session 9: the same configuration without the rescue probes
    Config plain{"no-rescue", tuned};
    plain.options.rescue_probes = 0;
    configs.push_back(plain);
  }
  if (without_doubtful_polish) {  // the chain of session 11: doubtful fits left unpolished
    Config plain{"no-doubtful-polish", tuned};
    plain.options.polish_doubtful = false;
    configs.push_back(plain);
  }
  configs.push_back({"after", tuned});
  int bad_high = 0;
  for (const Config& c : configs) bad_high += RunConfig(c, cases, made, static_cast<int>(first_seed), verbose);
  return bad_high == 0 ? 0 : 1;
}
