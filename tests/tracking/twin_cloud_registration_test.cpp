// Global registration of the twin onto stereo clouds of the synthetic stereo scene (4.5 mm baseline, rendered in
// memory): the clouds are reconstructed as the Register tab does it, inside the twin's region at a working pose
// 5 mm / 5 deg off, so they hold background around the rim and millimetres of depth noise. The result must be within
// 5 mm / 5 deg of the ground truth and trusted; a cloud of something else must not be trusted.
#include "tracking/twin_cloud_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/registration_metrics.h"
#include "tracking/stereo_registration.h"

namespace twinlabel {
namespace {

const TriangleMesh& Parenchyma(const PatientTwin& twin) {
  return twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
}

TEST(TwinCloudGlobal, StereoCloudsOfSeveralScenesLandWithin5mm5deg) {
  struct Case {
    uint32_t seed;
    int frame;
  };
  // Before this registration existed, plain RegisterGlobal on these clouds was 5-85 mm / 3-101 deg off.
  const Case cases[] = {{1, 3}, {2, 29}, {3, 29}, {4, 3}};
  int trusted = 0;
  for (const Case& c : cases) {
    SynthSceneOptions so;
    so.preset = SynthPreset::kStereo;
    so.num_frames = 40;
    so.seed = c.seed;
    const SynthScene scene = MakeSynthScene(so);
    SynthRenderer renderer(scene);
    const PatientTwin& twin = scene.kidney.twin;
    const Rigid3 truth = scene.frames[static_cast<size_t>(c.frame)].cam_from_twin;
    const Rigid3 working =
        truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized())),
                       Eigen::Vector3d(3, -4, 0));
    const SynthFrame left = renderer.Render(c.frame, SynthView::kLeft);
    const SynthFrame right = renderer.Render(c.frame, SynthView::kRight);
    auto cloud = ComputeTwinStereoCloud(left.bgr, right.bgr, scene.MakeCalibration(), twin, working, {},
                                        StereoRegistrationOptions());
    ASSERT_TRUE(cloud.ok()) << cloud.status().message();
    auto r = RegisterTwinToCloudGlobal(cloud->points, twin);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double mve = MeanVertexError(Parenchyma(twin), r->cam_from_twin, truth);
    const double deg = RotationDistance(r->cam_from_twin, truth) * 180 / M_PI;
    std::printf("[ twin cloud global ] seed %u frame %d: %zu points, %zu of %zu voxels kept; %.2f mm, %.2f deg; "
                "visible fitness %.2f (next %.2f), %s, %.0f ms\n",
                c.seed, c.frame, r->cloud_points, r->cloud_voxels_kept, r->cloud_voxels, mve, deg, r->visible_fitness,
                r->runner_up_fitness, r->trusted ? "trusted" : "not trusted", r->time_ms);
    EXPECT_LT(mve, 5.0) << "seed " << c.seed << " frame " << c.frame;
    EXPECT_LT(deg, 5.0) << "seed " << c.seed << " frame " << c.frame;
    EXPECT_TRUE(r->trusted) << "seed " << c.seed << " frame " << c.frame;
    // The cleaning drops the background around the rim: a part of the cloud goes, most of it stays.
    EXPECT_LT(r->cloud_voxels_kept, r->cloud_voxels);
    EXPECT_GT(r->cloud_voxels_kept, r->cloud_voxels / 3);
    trusted += r->trusted;
  }
  EXPECT_EQ(trusted, 4);
}

TEST(TwinCloudGlobal, ACloudOfSomethingElseIsNotTrusted) {
  SynthSceneOptions so;
  so.preset = SynthPreset::kStereo;
  so.num_frames = 2;
  const SynthScene scene = MakeSynthScene(so);
  // A gently curved sheet 200 mm away, 90 x 90 mm with 1 mm noise: there is no kidney in it.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 1.0);
  std::vector<Eigen::Vector3d> sheet;
  for (double x = -45; x <= 45; x += 0.7)
    for (double y = -45; y <= 45; y += 0.7) sheet.emplace_back(x, y, 200 + 0.004 * (x * x + y * y) + noise(rng));
  auto r = RegisterTwinToCloudGlobal(sheet, scene.kidney.twin);
  if (r.ok()) {
    std::printf("[ twin cloud global ] sheet: visible fitness %.2f (next %.2f)\n", r->visible_fitness,
                r->runner_up_fitness);
    EXPECT_FALSE(r->trusted);
  }
  EXPECT_FALSE(RegisterTwinToCloudGlobal({}, scene.kidney.twin).ok());
  TwinCloudGlobalOptions bad;
  bad.hypotheses = 0;
  EXPECT_FALSE(RegisterTwinToCloudGlobal(sheet, scene.kidney.twin, bad).ok());
}

}  // namespace
}  // namespace twinlabel
