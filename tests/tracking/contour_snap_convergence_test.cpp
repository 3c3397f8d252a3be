#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/contour_snap.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

// The offset of a start from the truth: a turn about the twin's own centre and a shift (twin frame).
Rigid3 Offset(const Rigid3& truth, double deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_mm) {
  return truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())), t_mm);
}

struct Start {
  double deg;
  Eigen::Vector3d axis, t_mm;
};

const Start kStarts[] = {{3, {1, 0, 0}, {3, 0, 0}},   {4, {0, 1, 1}, {0, -2, 3}}, {5, {1, -1, 0}, {3, 3, 0}},
                         {3, {0, 0, 1}, {-3, 0, -2}}, {5, {1, 1, 1}, {0, 4, 0}},   {4, {0, 1, 0}, {2, 2, 2}}};

// "converged" means the fit stopped improving: its last rounds moved and improved less than the thresholds, and
// the figures it reports say so.
void ExpectFiguresAgree(const ContourSnapResult& r, const ContourSnapOptions& o) {
  if (r.converged) {
    EXPECT_LT(r.last_step_px, o.min_step_px);
    EXPECT_LT(r.last_relative_improvement, o.min_relative_improvement);
    EXPECT_EQ(r.window_rounds, o.converged_rounds);
  } else {
    EXPECT_TRUE(r.window_rounds < o.converged_rounds || r.last_step_px >= o.min_step_px ||
                r.last_relative_improvement >= o.min_relative_improvement);
  }
}

TEST(ContourSnapConvergence, ASnapThatLandsReportsConvergedAndACappedOneDoesNot) {
  SynthSceneOptions so;
  so.num_frames = 40;
  so.seed = 5;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  const ContourSnapOptions options;
  constexpr double kLanded = 1.5;
  int landed = 0, landed_converged = 0;
  for (int frame : {5, 20}) {
    const SynthFrame image = renderer.Render(frame);
    const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
    for (const Start& s : kStarts) {
      const Rigid3 init = Offset(truth, s.deg, s.axis, s.t_mm);
      auto r = SnapContour(image.bgr, scene.camera, twin, init, options);
      ASSERT_TRUE(r.ok()) << r.status().message();
      const double before = MeanVertexError(kidney, init, truth), after = MeanVertexError(kidney, r->cam_from_twin, truth);
      std::printf("[ snap convergence ] frame %d: %.2f -> %.2f mm, converged %d after %d rounds (last step %.3f px %.3f mm "
                  "%.3f deg, improvement %.3f, final-range rounds %d), edge RMS %.2f px\n",
                  frame, before, after, r->converged, r->rounds, r->last_step_px, r->last_step_mm, r->last_step_deg,
                  r->last_relative_improvement, r->window_rounds, r->rms_px);
      ExpectFiguresAgree(*r, options);
      // A mono silhouette fixes the depth least: on this scene the snap's floor is 1.1-1.5 mm (none lands within
      // 1 mm), so "landed" is within 1.5 mm here.
      if (after <= kLanded) {
        ++landed;
        landed_converged += r->converged;
        EXPECT_TRUE(r->converged) << "frame " << frame << ": landed at " << after << " mm";
      }
      // Stopped by a cap while still improving: one round of one Gauss-Newton step from the same start.
      ContourSnapOptions capped = options;
      capped.search_px = {16};
      capped.extra_rounds = 0;
      capped.gauss_newton_iterations = 1;
      capped.translation_first_px.clear();
      auto c = SnapContour(image.bgr, scene.camera, twin, init, capped);
      ASSERT_TRUE(c.ok()) << c.status().message();
      std::printf("[ snap convergence ]   capped at one step: %.2f mm, converged %d (step %.3f px, improvement %.3f)\n",
                  MeanVertexError(kidney, c->cam_from_twin, truth), c->converged, c->last_step_px,
                  c->last_relative_improvement);
      EXPECT_FALSE(c->converged);
      EXPECT_TRUE(c->last_relative_improvement >= capped.min_relative_improvement || c->last_step_px >= capped.min_step_px)
          << "the capped snap was still improving";
      ExpectFiguresAgree(*c, capped);
    }
  }
  std::printf("[ snap convergence ] %d of %d starts landed within %.1f mm, %d of them converged\n", landed,
              2 * static_cast<int>(std::size(kStarts)), kLanded, landed_converged);
  EXPECT_GE(landed, 3);
}

}  // namespace
}  // namespace twinlabel
