#include "tracking/keyframe_proposal.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

Rigid3 Perturb(const Rigid3& truth, double mm, double deg, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d axis(n(rng), n(rng), n(rng)), shift(n(rng), n(rng), n(rng));
  return truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())),
                        shift.normalized() * mm);
}

// Starts at a learned model's typical error (4-7 mm, 3-5 deg) and two far ones (12-15 mm), proposed by the chain
// without its rescue probes (the chain of session 9, which leaves some of them in wrong basins) and by the default
// chain: no proposal worse than 3 mm mean vertex error (exact ground truth) is graded high by either, and the rescue
// probes leave fewer proposals worse than 3 mm and no fewer within 1 mm. (Whether a far start's bad proposal is
// graded review or not trusted depends on the last bits of the snap: under clang -O1 one at 4.15 mm was graded
// review.)
TEST(KeyframeProposal, NoProposalWorseThan3mmIsGradedHighAndTheRescueProbesFixSome) {
  SynthSceneOptions so;
  so.num_frames = 40;
  so.seed = 11;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> mm(4, 7), deg(3, 5);
  const int frames[] = {4, 12, 20, 28, 36, 8, 24, 32};
  std::vector<Rigid3> starts;
  for (size_t i = 0; i < std::size(frames); ++i) {
    const Rigid3 truth = scene.frames[static_cast<size_t>(frames[i])].cam_from_twin;
    if (i >= 6) {
      starts.push_back(Perturb(truth, 12 + i, 10, rng));
    } else {
      const double d = deg(rng), m = mm(rng);  // in this order on every compiler (gcc's argument order before)
      starts.push_back(Perturb(truth, m, d, rng));
    }
  }
  // Under the sanitizers (TWINLABEL_SANITIZED, 20-30 times slower) the near start of frame 12 and the two far ones
  // run (clang's snaps differ in their last bits: there the two far starts are the bad ones, 3.3-4.7 mm).
  std::vector<size_t> run;
  for (size_t i = 0; i < std::size(frames); ++i)
    if (std::getenv("TWINLABEL_SANITIZED") == nullptr || frames[i] == 12 || i >= 6) run.push_back(i);
  KeyframeProposalOptions without_rescue;
  without_rescue.rescue_probes = 0;
  int worse[2] = {0, 0}, within_1[2] = {0, 0};
  for (int config = 0; config < 2; ++config) {
    const KeyframeProposalOptions options = config == 0 ? without_rescue : KeyframeProposalOptions();
    int not_high = 0;
    for (size_t i : run) {
      const int frame = frames[i];
      const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
      const SynthFrame image = renderer.Render(frame);
      auto p = ProposeKeyframe(image.bgr, scene.camera, twin, {{ProposalStartKind::kLearned, starts[i]}}, options);
      ASSERT_TRUE(p.ok()) << p.status().message();
      const double e0 = MeanVertexError(kidney, starts[i], truth), e = MeanVertexError(kidney, p->cam_from_twin, truth);
      std::printf("[ proposal ] %s frame %2d: %.2f -> %.2f mm, %s (share %.2f, RMS %.2f px, spread %.2f mm), %.0f ms\n",
                  config == 0 ? "no rescue" : "default  ", frame, e0, e, ProposalGradeName(p->grade),
                  p->figures.matched_share, p->figures.edge_rms_px, p->figures.start_spread_mm, p->cpu_ms);
      EXPECT_EQ(p->start_kind, ProposalStartKind::kLearned);
      EXPECT_EQ(p->grade == ProposalGrade::kHigh, p->reasons.empty());
      within_1[config] += e <= 1.0;
      if (e > 3.0) {
        ++worse[config];
        EXPECT_NE(p->grade, ProposalGrade::kHigh) << "frame " << frame << ": " << e << " mm graded high";
      }
      not_high += p->grade != ProposalGrade::kHigh;
    }
    EXPECT_GE(not_high, worse[config]);
  }
  EXPECT_GE(worse[0], 1);  // the test saw bad proposals to grade
  EXPECT_LT(worse[1], worse[0]) << "the rescue probes fixed none of the proposals worse than 3 mm";
  EXPECT_GE(within_1[1], within_1[0]);
}

// The polish (a last snap with twice the contour samples and a narrower last range) on starts at a learned model's
// typical error: it is kept for fits that are not doubtful, its figures are the ones reported (its samples), and the
// proposals end nearer the truth on average than without it.
TEST(KeyframeProposal, ThePolishBringsGoodFitsNearerTheTruth) {
  SynthSceneOptions so;
  so.num_frames = 30;  // at the bench's 640x512 (at 320x256 the snap ends 1.5-2.7 mm off either way)
  so.seed = 17;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  std::mt19937 rng(5);
  KeyframeProposalOptions unpolished;
  unpolished.polish_samples = 0;
  const KeyframeProposalOptions polished;
  ASSERT_GT(polished.polish_samples, polished.snap.samples);
  double sum[2] = {0, 0};
  int kept = 0;
  // Under the sanitizers (TWINLABEL_SANITIZED, 20-30 times slower) the first two frames only.
  const bool sanitized = std::getenv("TWINLABEL_SANITIZED") != nullptr;
  std::vector<int> frames = {3, 11, 19, 27};
  if (sanitized) frames.resize(2);
  for (int frame : frames) {
    const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
    const double m = 4 + 0.5 * (frame % 4), d = 3 + 0.25 * (frame % 5);
    const Rigid3 start = Perturb(truth, m, d, rng);
    const SynthFrame image = renderer.Render(frame);
    auto a = ProposeKeyframe(image.bgr, scene.camera, twin, {{ProposalStartKind::kLearned, start}}, unpolished);
    auto b = ProposeKeyframe(image.bgr, scene.camera, twin, {{ProposalStartKind::kLearned, start}}, polished);
    ASSERT_TRUE(a.ok() && b.ok());
    const double ea = MeanVertexError(kidney, a->cam_from_twin, truth), eb = MeanVertexError(kidney, b->cam_from_twin, truth);
    std::printf("[ polish ] frame %2d: %.2f mm without, %.2f mm with (%s, %d samples)\n", frame, ea, eb,
                b->polished ? "kept" : "not kept", b->snap.sampled);
    EXPECT_FALSE(a->polished);
    if (b->polished) {
      ++kept;
      EXPECT_GT(b->snap.sampled, polished.snap.samples) << "the figures are not the polish snap's";
    }
    sum[0] += ea;
    sum[1] += eb;
  }
  EXPECT_GE(kept, sanitized ? 1 : 2);
  EXPECT_LT(sum[1], sum[0]) << "the polish did not bring the proposals nearer the truth";
}

// A doubtful fit (here every fit: the rescue's trigger at 0, no rescue probes) is polished too, but graded no better
// than its figures before the polish: with a high grade that only the polished misfit (or RMS) meets, the proposal
// stays below high and says why.
TEST(KeyframeProposal, APolishedDoubtfulFitIsGradedNoBetterThanBeforeItsPolish) {
  SynthSceneOptions so;
  so.num_frames = 12;
  so.seed = 17;
  so.width = 320;
  so.height = 256;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const int frame = 5;
  std::mt19937 rng(9);
  const Rigid3 start = Perturb(scene.frames[frame].cam_from_twin, 4, 3, rng);
  const SynthFrame image = renderer.Render(frame);
  KeyframeProposalOptions options;
  options.rescue_above_misfit = 0;
  options.rescue_above_rms_px = 0;
  options.rescue_probes = 0;
  KeyframeProposalOptions unpolished = options;
  unpolished.polish_samples = 0;
  const std::vector<ProposalStart> starts = {{ProposalStartKind::kLearned, start}};
  auto a = ProposeKeyframe(image.bgr, scene.camera, scene.kidney.twin, starts, unpolished);
  auto b = ProposeKeyframe(image.bgr, scene.camera, scene.kidney.twin, starts, options);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(b->polished) << "the polish was not kept: nothing to compare";
  // A high grade decided by the one figure the polish lowered, its threshold between the two values.
  ProposalGradeOptions g;
  g.high_min_matched_share = 0;
  g.high_max_rotation_sigma_deg = 90;
  g.high_max_start_spread_mm = 100;
  g.high_min_snaps = 1;
  g.high_max_edge_misfit = g.high_max_edge_rms_px = 100;
  const ProposalFigures &before = a->figures, &after = b->figures;
  std::printf("[ polish ] misfit %.3f -> %.3f, rms %.3f -> %.3f px\n", before.edge_misfit, after.edge_misfit,
              before.edge_rms_px, after.edge_rms_px);
  if (after.edge_misfit < before.edge_misfit) {
    g.high_max_edge_misfit = 0.5 * (after.edge_misfit + before.edge_misfit);
  } else {
    ASSERT_LT(after.edge_rms_px, before.edge_rms_px) << "the polish lowered neither figure";
    g.high_max_edge_rms_px = 0.5 * (after.edge_rms_px + before.edge_rms_px);
  }
  g.untrusted_min_edge_misfit = g.untrusted_min_edge_rms_px = 100;
  g.untrusted_min_start_spread_mm = 100;
  ASSERT_TRUE(after.converged) << "high is out of reach either way";
  ASSERT_EQ(GradeProposal(after, g, nullptr), ProposalGrade::kHigh);
  ASSERT_NE(GradeProposal(before, g, nullptr), ProposalGrade::kHigh);
  options.grade = g;
  auto c = ProposeKeyframe(image.bgr, scene.camera, scene.kidney.twin, starts, options);
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->polished);
  EXPECT_EQ(c->grade, GradeProposal(before, g, nullptr));
  bool said = false;
  for (const std::string& r : c->reasons) said = said || r.find("before the polish") != std::string::npos;
  EXPECT_TRUE(said) << "the grade does not say it comes from before the polish";
}

TEST(KeyframeProposal, GradesFromFiguresAndRefusesBadInput) {
  ProposalFigures good;
  good.converged = true;
  good.matched_share = 0.9;
  good.edge_rms_px = 1.2;
  good.edge_misfit = 1.2;
  good.weakest_rotation_sigma_deg = 0.4;
  good.start_spread_mm = 0.3;
  good.snaps = 4;
  std::vector<std::string> reasons;
  EXPECT_EQ(GradeProposal(good, {}, &reasons), ProposalGrade::kHigh);
  EXPECT_TRUE(reasons.empty());
  ProposalFigures moving = good;
  moving.converged = false;
  EXPECT_EQ(GradeProposal(moving, {}, &reasons), ProposalGrade::kReview);
  ASSERT_EQ(reasons.size(), 1u);
  EXPECT_NE(reasons[0].find("still moving"), std::string::npos);
  ProposalFigures apart = good;
  apart.start_spread_mm = 5;
  EXPECT_EQ(GradeProposal(apart, {}, &reasons), ProposalGrade::kNotTrusted);
  ProposalFigures missing = good;  // a small RMS over the edges it found, but much of the contour misses them
  missing.edge_misfit = 2.1;
  EXPECT_EQ(GradeProposal(missing, {}, &reasons), ProposalGrade::kNotTrusted);
  ASSERT_EQ(reasons.size(), 1u);
  EXPECT_NE(reasons[0].find("misses the edges"), std::string::npos) << reasons[0];
  ProposalGradeOptions no_misfit_rule;
  no_misfit_rule.untrusted_min_edge_misfit = 0;
  EXPECT_EQ(GradeProposal(missing, no_misfit_rule, &reasons), ProposalGrade::kReview);
  ProposalGrade g;
  EXPECT_TRUE(ProposalGradeFromName("not_trusted", &g));
  EXPECT_EQ(g, ProposalGrade::kNotTrusted);
  EXPECT_FALSE(ProposalGradeFromName("great", &g));

  SynthSceneOptions so;
  so.num_frames = 2;
  so.width = 320;
  so.height = 256;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const SynthFrame image = renderer.Render(0);
  EXPECT_FALSE(ProposeKeyframe(image.bgr, scene.camera, scene.kidney.twin, {}).ok());
  EXPECT_FALSE(ProposeKeyframe(cv::Mat(), scene.camera, scene.kidney.twin,
                               {{ProposalStartKind::kTracked, scene.frames[0].cam_from_twin}})
                   .ok());
  const Rigid3 away(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -300));
  auto r = ProposeKeyframe(image.bgr, scene.camera, scene.kidney.twin, {{ProposalStartKind::kTracked, away}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no start could be snapped"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace twinlabel
