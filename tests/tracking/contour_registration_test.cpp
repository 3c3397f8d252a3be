// Contour-guided registration from 5 mm / 5 deg off, to the organ's outline and the tumour's analytic silhouette.
#include "tracking/contour_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "core/mesh_primitives.h"
#include "tracking/contour_snap.h"
#include "tracking/registration_metrics.h"
#include "tests/tracking/tracking_scene.h"

namespace twinlabel {
namespace {

const Eigen::Vector3d kTumourCentre(18.0, -6.0, 14.0);
constexpr double kTumourRadius = 9.0;

PatientTwin MakeTwin() {
  PatientTwin twin;
  TwinStructure organ;
  organ.name = "parenchyma";
  organ.role = StructureRole::kParenchyma;
  organ.mesh = MakeEllipsoid(Eigen::Vector3d(40.0, 26.0, 20.0), 16);
  twin.structures.push_back(organ);
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeUvSphere(kTumourRadius, 64, 32);
  for (Eigen::Vector3f& p : tumour.mesh.positions) p += kTumourCentre.cast<float>();
  twin.structures.push_back(tumour);
  return twin;
}

std::vector<Eigen::Vector2d> SphereSilhouette(const CameraModel& camera, const Eigen::Vector3d& centre, double radius,
                                              int n) {
  const Eigen::Vector3d axis = centre.normalized();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const double alpha = std::asin(radius / centre.norm());
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * i / n;
    out.push_back(camera.Project(100.0 * (std::cos(alpha) * axis + std::sin(alpha) * (std::cos(phi) * u + std::sin(phi) * v))));
  }
  return out;
}

TEST(ContourRegistration, FromFiveMmAndFiveDegreesOffItEndsWithinOneAndAHalfMm) {
  const PatientTwin twin = MakeTwin();
  Eigen::Matrix3d K;
  K << 300, 0, 159.5, 0, 300, 127.5, 0, 0, 1;
  const CameraModel camera = CameraModel::FromK(K, 320, 256, {-0.15, 0.03, 0.0, 0.0, 0.0}).value();
  const Rigid3 truth(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 0.4, 0.2).normalized())),
                     Eigen::Vector3d(-4.0, 2.0, 150.0));
  // Observed: the organ's outline (rendered finer than the registration renders it) and the tumour's true outline.
  ContourMetricsOptions fine;
  fine.supersample = 8;
  auto organ = ProjectStructureOutline(camera, twin, 0, truth, fine);
  ASSERT_TRUE(organ.ok() && !organ->empty());
  std::vector<StructureContour> observed = {
      {"parenchyma", (*organ)[0].points, true},
      {"tumour", SphereSilhouette(camera, truth * kTumourCentre, kTumourRadius, 90), true}};

  const Eigen::Vector3d c = twin.Centroid();
  int k = 0;
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0.3), Eigen::Vector3d(0.2, 0.3, 1)}) {
    const Eigen::Vector3d shift = 5.0 * Eigen::Vector3d(k == 0 ? 1 : 0, k == 1 ? 1 : 0.6, k == 2 ? 1 : 0.0).normalized();
    const Eigen::Vector3d c_cam = truth * c;
    const Rigid3 start = Rigid3(Eigen::Quaterniond::Identity(), c_cam + shift) *
                         Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * M_PI / 180, axis.normalized())),
                                Eigen::Vector3d::Zero()) *
                         Rigid3(Eigen::Quaterniond::Identity(), -c_cam) * truth;
    const double before = testing::VertexError(twin, start, truth).x();
    auto r = RegisterToContours(camera, twin, start, observed);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double after = testing::VertexError(twin, r->cam_from_twin, truth).x();
    std::printf("start %d: vertex error %.2f -> %.2f mm, contour %.2f -> %.2f px, %d rounds\n", k, before, after,
                r->mean_px_before, r->mean_px, r->rounds);
    EXPECT_GT(before, 4.0);
    EXPECT_LE(after, 0.5) << "start " << k;  // the issue asks for <= 1.5 mm
    EXPECT_LT(r->mean_px, 0.5 * r->mean_px_before);
    ++k;
  }
  EXPECT_FALSE(RegisterToContours(camera, twin, truth, {{"spleen", observed[0].points_px, true}}).ok());
  EXPECT_FALSE(RegisterToContours(camera, twin, truth, {}).ok());
}

// On the synthetic kidney scene, from the contour snap test's 5 mm / 5 deg starts: the alignment to the organ's and
// the exophytic tumour's observed outlines against the snap of the silhouette to the image's edges. The observed
// outlines here are exact (rendered at the true pose): a favourable case for the contours.
TEST(ContourRegistration, BeatsTheSilhouetteSnapOnTheSyntheticKidney) {
  SynthSceneOptions so;
  so.num_frames = 21;
  so.seed = 5;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  const int frame = 20;
  const SynthFrame image = renderer.Render(frame);
  const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
  ContourMetricsOptions fine;
  fine.supersample = 8;
  std::vector<StructureContour> observed;
  for (const char* name : {"parenchyma", "tumour_exophytic"}) {
    auto outline = ProjectStructureOutline(scene.camera, twin, twin.FindName(name), truth, fine);
    ASSERT_TRUE(outline.ok() && !outline->empty()) << name;
    observed.push_back({name, (*outline)[0].points, true});
  }
  struct Start {
    double deg;
    Eigen::Vector3d axis, t_mm;
  };
  // Two of the snap test's four starts (640x512: snap 0.17-0.18 mm, 1.33-1.44 before rim_offset_px; contours 0.00).
  const Start starts[] = {{5, {1, 0, 0}, {5, 0, 0}}, {5, {1, -1, 0}, {3, 4, 0}}};
  double snap_sum = 0, contour_sum = 0;
  for (const Start& st : starts) {
    const Rigid3 init =
        truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(st.deg * M_PI / 180, st.axis.normalized())), st.t_mm);
    auto snap = SnapContour(image.bgr, scene.camera, twin, init);
    ASSERT_TRUE(snap.ok()) << snap.status().message();
    auto aligned = RegisterToContours(scene.camera, twin, init, observed);
    ASSERT_TRUE(aligned.ok()) << aligned.status().message();
    const double before = MeanVertexError(kidney, init, truth);
    const double by_snap = MeanVertexError(kidney, snap->cam_from_twin, truth);
    const double by_contours = MeanVertexError(kidney, aligned->cam_from_twin, truth);
    std::printf("[ contours vs snap ] mean vertex error %.2f mm -> snap %.2f mm, contours %.2f mm (%.2f -> %.2f px)\n",
                before, by_snap, by_contours, aligned->mean_px_before, aligned->mean_px);
    EXPECT_LE(by_contours, 1.5);
    snap_sum += by_snap;
    contour_sum += by_contours;
  }
  EXPECT_LT(contour_sum, snap_sum);

  // Clicked contours are not exact: a point every 3 px with 1 px of noise each still ends within the goal.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<StructureContour> clicked;
  for (const StructureContour& c : observed) {
    StructureContour k{c.structure, {}, true};
    for (const Eigen::Vector2d& p : c.points_px)
      if (k.points_px.empty() || (p - k.points_px.back()).norm() >= 3.0) k.points_px.push_back(p);
    for (Eigen::Vector2d& p : k.points_px) p += Eigen::Vector2d(noise(rng), noise(rng));
    clicked.push_back(std::move(k));
  }
  const Rigid3 init = truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitX())),
                                     Eigen::Vector3d(5, 0, 0));
  auto noisy = RegisterToContours(scene.camera, twin, init, clicked);
  ASSERT_TRUE(noisy.ok()) << noisy.status().message();
  const double by_noisy = MeanVertexError(kidney, noisy->cam_from_twin, truth);
  std::printf("[ contours, 1 px noise ] mean vertex error %.2f mm\n", by_noisy);
  EXPECT_LE(by_noisy, 1.5);
}

}  // namespace
}  // namespace twinlabel
