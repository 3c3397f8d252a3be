// Contour-guided registration with the silhouette-to-edge term (ContourRegistrationOptions::edge_weight) on the
// synthetic kidney, with partly hidden, clicked observed contours (half of each outline, one open arc, a point every
// 3 px with 0.5 px noise, as `twinlabel synth --observed-contours --contour-hidden 0.5 --contour-noise 0.5` stores
// them), from 5 mm / 5 deg starts: against the contours alone and the silhouette snap alone on the same starts.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/contour_registration.h"
#include "tracking/contour_snap.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

// The outline of a structure at the true pose (8x), a point every 3 px, with `hidden` of it left out: one open arc
// from a seeded random start (labelling/synthetic_contours.cpp does the same for `synth`).
std::vector<StructureContour> HiddenContours(const SynthScene& scene, const Rigid3& truth, double hidden,
                                             double noise_px, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, noise_px);
  ContourMetricsOptions fine;
  fine.supersample = 8;
  std::vector<StructureContour> out;
  for (const char* name : {"parenchyma", "tumour_exophytic"}) {
    const PatientTwin& twin = scene.kidney.twin;
    auto outline = ProjectStructureOutline(scene.camera, twin, twin.FindName(name), truth, fine);
    if (!outline.ok()) continue;
    for (const OutlinePolyline& line : *outline) {
      std::vector<Eigen::Vector2d> kept;
      for (const Eigen::Vector2d& p : line.points)
        if (kept.empty() || (p - kept.back()).norm() >= 3.0) kept.push_back(p);
      if (kept.size() < 3) continue;
      const size_t n = kept.size();
      const size_t keep = std::max<size_t>(2, static_cast<size_t>(std::lround((1.0 - hidden) * n)));
      const size_t start = std::uniform_int_distribution<size_t>(0, n - 1)(*rng);
      StructureContour c{name, {}, false};
      for (size_t k = 0; k < keep; ++k) {
        const double dy = noise(*rng);  // y first on every compiler (argument order is not fixed; gcc's was)
        const double dx = noise(*rng);
        c.points_px.push_back(kept[(start + k) % n] + Eigen::Vector2d(dx, dy));
      }
      out.push_back(std::move(c));
    }
  }
  return out;
}

TEST(ContourEdgeRegistration, TheEdgeTermHelpsHalfHiddenContoursAndBeatsTheSnapAlone) {
  SynthSceneOptions so;
  so.num_frames = 21;
  so.seed = 5;
  so.width = 320;
  so.height = 256;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  struct Start {
    double deg;
    Eigen::Vector3d axis, t_mm;
  };
  // The contour snap test's 5 mm / 5 deg offsets (twin frame).
  const Start starts[] = {{5, {1, 0, 0}, {5, 0, 0}},
                          {5, {0, 1, 1}, {0, -3, 4}},
                          {5, {1, -1, 0}, {3, 4, 0}},
                          {5, {0, 0, 1}, {-4, 0, -3}}};
  ContourRegistrationOptions with_edges;
  with_edges.edge_weight = 1.0;
  std::mt19937 rng(7);
  double sum_contours = 0, sum_edges = 0, sum_snap = 0;
  int n = 0;
  // Under the sanitizers (TWINLABEL_SANITIZED, 20-30 times slower) two starts run the code paths; the accuracy
  // comparisons over all four are made in the normal build.
  const bool sanitized = std::getenv("TWINLABEL_SANITIZED") != nullptr;
  const size_t used_starts = sanitized ? 2 : sizeof(starts) / sizeof(starts[0]);
  for (int frame : {5}) {
    const SynthFrame image = renderer.Render(frame);
    const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
    const std::vector<StructureContour> observed = HiddenContours(scene, truth, 0.5, 0.5, &rng);
    ASSERT_GE(observed.size(), 2u);
    for (size_t k = 0; k < used_starts; ++k) {
      const Start& st = starts[k];
      const Rigid3 init =
          truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(st.deg * M_PI / 180, st.axis.normalized())), st.t_mm);
      auto alone = RegisterToContours(scene.camera, twin, init, observed);
      ASSERT_TRUE(alone.ok()) << alone.status().message();
      auto edges = RegisterToContours(scene.camera, twin, init, observed, with_edges, image.bgr);
      ASSERT_TRUE(edges.ok()) << edges.status().message();
      auto snap = SnapContour(image.bgr, scene.camera, twin, init);
      ASSERT_TRUE(snap.ok()) << snap.status().message();
      const double e0 = MeanVertexError(kidney, init, truth);
      const double e_alone = MeanVertexError(kidney, alone->cam_from_twin, truth);
      const double e_edges = MeanVertexError(kidney, edges->cam_from_twin, truth);
      const double e_snap = MeanVertexError(kidney, snap->cam_from_twin, truth);
      std::printf("[ half-hidden contours ] frame %d: %.2f mm -> contours %.2f, contours+edges %.2f (edge RMS %.2f px, "
                  "%d/%d matched, contour %.2f px), snap %.2f mm\n",
                  frame, e0, e_alone, e_edges, edges->edge_rms_px, edges->edge_matched, edges->edge_sampled,
                  edges->mean_px, e_snap);
      EXPECT_GT(edges->edge_matched, 0);
      EXPECT_LT(edges->mean_px, edges->mean_px_before);
      sum_contours += e_alone;
      sum_edges += e_edges;
      sum_snap += e_snap;
      ++n;
    }
  }
  std::printf("[ half-hidden contours ] mean vertex error over %d starts: contours %.2f mm, contours+edges %.2f mm, "
              "snap %.2f mm\n",
              n, sum_contours / n, sum_edges / n, sum_snap / n);
  if (!sanitized) {
    EXPECT_LT(sum_edges, sum_contours);
    EXPECT_LT(sum_edges, sum_snap);
    EXPECT_LE(sum_edges / n, 1.5);  // the goal
  }

  // The edge term needs the image.
  EXPECT_FALSE(RegisterToContours(scene.camera, twin, scene.frames[5].cam_from_twin,
                                  HiddenContours(scene, scene.frames[5].cam_from_twin, 0.5, 0.5, &rng), with_edges,
                                  cv::Mat())
                   .ok());
}

}  // namespace
}  // namespace twinlabel
