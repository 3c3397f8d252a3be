#include "tracking/stereo_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "assets/synth_render.h"
#include "assets/stereo_frames.h"
#include "assets/synth_scene.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

SynthSceneOptions StereoScene() {
  SynthSceneOptions o;
  o.preset = SynthPreset::kStereo;
  o.num_frames = 40;
  o.width = 640;
  o.height = 512;
  o.seed = 5;
  return o;
}

Rigid3 Offset(const Rigid3& pose, double deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_mm) {
  // A perturbation about the twin's own origin, as an expert's rough pose would be.
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())), t_mm);
  return pose * delta;
}

const TriangleMesh& Parenchyma(const PatientTwin& twin) {
  return twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
}

// Signed depth errors (cloud z - rendered z at the point's own pixel), sorted.
std::vector<double> DepthErrors(const StereoCloud& cloud, const SynthScene& scene, const SynthFrame& left) {
  std::vector<double> errors;
  for (const auto& p : cloud.points) {
    const Eigen::Vector2d uv = scene.camera.Project(p);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u < 0 || v < 0 || u >= left.depth.cols || v >= left.depth.rows) continue;
    const float z = left.depth.at<float>(v, u);
    if (std::isfinite(z)) errors.push_back(p.z() - z);
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

TEST(StereoCloud, SyntheticPairGivesDepthsOfTheRenderedSurface) {
  const SynthScene scene = MakeSynthScene(StereoScene());
  SynthRenderer renderer(scene);
  const int frame = 10;
  const SynthFrame left = renderer.Render(frame, SynthView::kLeft);
  const SynthFrame right = renderer.Render(frame, SynthView::kRight);
  const Calibration calibration = scene.MakeCalibration();
  const cv::Mat mask = TwinRegionMask(scene.camera, scene.kidney.twin, scene.frames[frame].cam_from_twin, 0);
  StereoCloudOptions o;
  o.min_depth_mm = 100;  // the scene is 150-250 mm deep: a 32 px search range
  auto cloud = ComputeStereoCloud(left.bgr, right.bgr, calibration, mask, o);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  ASSERT_GT(cloud->points.size(), 20000u);
  EXPECT_EQ(cloud->points.size(), cloud->colors.size());
  EXPECT_NEAR(cloud->baseline_mm, 4.5, 1e-9);
  EXPECT_GT(cloud->refined, 20000);
  const std::vector<double> refined = DepthErrors(*cloud, scene, left);
  ASSERT_GT(refined.size(), 20000u);
  // The same pair without the sub-pixel refinement: SGBM alone is biased (pixel locking).
  o.match.refine_radius = 0;
  auto plain = ComputeStereoCloud(left.bgr, right.bgr, calibration, mask, o);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(plain->refined, 0);
  const std::vector<double> sgbm = DepthErrors(*plain, scene, left);
  auto at = [](const std::vector<double>& e, double q) { return e[static_cast<size_t>(q * (e.size() - 1))]; };
  std::printf("[ stereo synth ] %zu points; depth error (mm) median %.2f, 10-90%% [%.2f, %.2f]; SGBM alone median "
              "%.2f, [%.2f, %.2f]\n",
              cloud->points.size(), at(refined, 0.5), at(refined, 0.1), at(refined, 0.9), at(sgbm, 0.5),
              at(sgbm, 0.1), at(sgbm, 0.9));
  // At 150-250 mm a disparity step of 1 px is about 16 mm of depth.
  EXPECT_LT(std::abs(at(refined, 0.5)), 0.6);
  EXPECT_LT(at(refined, 0.9) - at(refined, 0.1), 9.0);
  EXPECT_LT(std::abs(at(refined, 0.5)), std::abs(at(sgbm, 0.5)));
}

TEST(StereoCloud, RowInterlacedFrameDeinterlacedAndRectifiedAtFullHeight) {
  const SynthScene scene = MakeSynthScene(StereoScene());
  SynthRenderer renderer(scene);
  const int frame = 15;
  const SynthFrame left = renderer.Render(frame, SynthView::kLeft);
  const SynthFrame right = renderer.Render(frame, SynthView::kRight);
  // One packed frame as an interlaced scope records it: even rows from the left view, odd rows from the right.
  cv::Mat packed(left.bgr.size(), CV_8UC3);
  for (int y = 0; y < packed.rows; ++y) (y % 2 == 0 ? left.bgr : right.bgr).row(y).copyTo(packed.row(y));
  auto fields = SplitStereoFrame(packed, StereoLayout::kRowInterlaced);
  ASSERT_TRUE(fields.ok()) << fields.status().message();
  ASSERT_EQ(fields->left.rows, packed.rows / 2);
  // Field cameras: field row j is full row 2j (left) or 2j + 1 (right), so fy / 2 and cy / 2 or (cy - 1) / 2.
  Calibration field = scene.MakeCalibration();
  field.Q.reset();
  auto halve = [](CameraModel c, double row_offset) {
    c.height /= 2;
    c.fy /= 2;
    c.cy = (c.cy - row_offset) / 2;
    return c;
  };
  field.left = halve(field.left, 0);
  field.right = halve(*field.right, 1);
  StereoCloudOptions o;
  o.min_depth_mm = 100;
  o.rectify.output_height = packed.rows;
  cv::Mat mask = TwinRegionMask(field.left, scene.kidney.twin, scene.frames[frame].cam_from_twin, 0);
  auto cloud = ComputeStereoCloud(fields->left, fields->right, field, mask, o);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  EXPECT_EQ(cloud->rectified_left.rows, packed.rows);
  ASSERT_GT(cloud->points.size(), 10000u);
  const std::vector<double> e = DepthErrors(*cloud, scene, left);
  ASSERT_GT(e.size(), 10000u);
  auto at = [&e](double q) { return e[static_cast<size_t>(q * (e.size() - 1))]; };
  std::printf("[ stereo interlaced ] %zu points; depth error (mm) median %.2f, 10-90%% [%.2f, %.2f]\n",
              cloud->points.size(), at(0.5), at(0.1), at(0.9));
  EXPECT_LT(std::abs(at(0.5)), 1.0);
  EXPECT_LT(at(0.9) - at(0.1), 16.0);  // measured 12.3: half the rows of the full-frame pair
}

TEST(StereoRegistration, SyntheticSceneFromAnOffsetPoseWithin2mm) {
  const SynthScene scene = MakeSynthScene(StereoScene());
  SynthRenderer renderer(scene);
  const Calibration calibration = scene.MakeCalibration();
  const TriangleMesh& kidney = Parenchyma(scene.kidney.twin);
  struct Start {
    int frame;
    double deg;
    Eigen::Vector3d axis, t;
  };
  const Start starts[] = {{5, 3.0, {1, 0, 0}, {3, -2, 2}},
                          {20, 4.0, {0, 1, 1}, {-2, 3, -3}},
                          {35, 3.0, {1, -1, 0}, {2, 2, 4}}};
  for (const Start& s : starts) {
    const Rigid3 truth = scene.frames[static_cast<size_t>(s.frame)].cam_from_twin;
    const Rigid3 init = Offset(truth, s.deg, s.axis, s.t);
    const SynthFrame left = renderer.Render(s.frame, SynthView::kLeft);
    const SynthFrame right = renderer.Render(s.frame, SynthView::kRight);
    auto r = RegisterStereo(left.bgr, right.bgr, calibration, scene.kidney.twin, init);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double before = MeanVertexError(kidney, init, truth);
    const double after = MeanVertexError(kidney, r->cam_from_twin, truth);
    std::printf("[ stereo icp ] frame %d: %zu points, mean vertex error %.2f -> %.2f mm, translation %.2f mm, "
                "rotation %.2f deg, rmse %.2f -> %.2f mm, %d iterations, %.0f ms\n",
                s.frame, r->cloud.points.size(), before, after, TranslationDistance(r->cam_from_twin, truth),
                RotationDistance(r->cam_from_twin, truth) * 180 / M_PI, r->rmse_before, r->icp.rmse,
                r->icp.iterations, r->time_ms);
    EXPECT_GT(before, 3.0);
    EXPECT_LT(after, 2.0);
    EXPECT_LT(TranslationDistance(r->cam_from_twin, truth), 2.0);
    EXPECT_LT(r->icp.rmse, r->rmse_before);
  }
}

TEST(StereoCloud, RefusesBadInput) {
  SynthSceneOptions o = StereoScene();
  o.num_frames = 2;
  const SynthScene scene = MakeSynthScene(o);
  const Calibration stereo = scene.MakeCalibration();
  const cv::Mat img(512, 640, CV_8UC3, cv::Scalar(100, 100, 100));
  Calibration mono = stereo;
  mono.right.reset();
  EXPECT_FALSE(ComputeStereoCloud(img, img, mono, {}).ok());
  EXPECT_FALSE(ComputeStereoCloud(img(cv::Rect(0, 0, 320, 256)).clone(), img, stereo, {}).ok());
  EXPECT_FALSE(ComputeStereoCloud(img, img, stereo, cv::Mat(10, 10, CV_8U, cv::Scalar(255))).ok());
  cv::Mat f32;
  img.convertTo(f32, CV_32F);
  EXPECT_FALSE(ComputeStereoCloud(f32, img, stereo, {}).ok());
  StereoCloudOptions bad;
  bad.match.block_size = 4;
  EXPECT_FALSE(ComputeStereoCloud(img, img, stereo, {}, bad).ok());
  // A textureless pair gives too few points to register.
  auto r = RegisterStereo(img, img, stereo, scene.kidney.twin, scene.frames[0].cam_from_twin);
  EXPECT_FALSE(r.ok());
  // A pose that puts the twin behind the camera has no projected region.
  const Rigid3 behind(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -300));
  auto b = RegisterStereo(img, img, stereo, scene.kidney.twin, behind);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("not in view"), std::string::npos) << b.status().message();
}

}  // namespace
}  // namespace twinlabel
