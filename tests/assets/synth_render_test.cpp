#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "core/rasterizer.h"

namespace twinlabel {
namespace {

SynthSceneOptions SmallScene(SynthPreset preset) {
  SynthSceneOptions o;
  o.preset = preset;
  o.num_frames = 30;
  o.width = 320;
  o.height = 256;
  o.seed = 3;
  return o;
}

bool IsTwin(int16_t label, const SynthScene& scene) {
  return label >= 0 && label < static_cast<int>(scene.kidney.twin.structures.size());
}

// IoU between the twin drawn alone with the ground-truth pose and the generator's twin labels. Pixels where
// the instrument hides the twin count as twin in the generator's labels.
double GroundTruthIou(const SynthScene& scene, const SynthFrame& frame, int index) {
  const RasterImage alone = Rasterize(scene.camera, scene.frames[index].cam_from_twin, scene.kidney.twin);
  size_t inter = 0, uni = 0;
  for (int y = 0; y < frame.labels.rows; ++y)
    for (int x = 0; x < frame.labels.cols; ++x) {
      const int16_t l = frame.labels.at<int16_t>(y, x);
      const bool gt = alone.Covered(x, y);
      const bool rendered = IsTwin(l, scene) || (l == kSynthLabelInstrument && gt);
      inter += gt && rendered;
      uni += gt || rendered;
    }
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

TEST(SynthScene, PresetsAndOptions) {
  EXPECT_EQ(*PresetFromName("occlusion"), SynthPreset::kOcclusion);
  EXPECT_FALSE(PresetFromName("wobbly").ok());
  SynthSceneOptions o;
  EXPECT_TRUE(o.Check());
  o.width = 321;
  EXPECT_FALSE(o.Check());
  EXPECT_THROW(MakeSynthScene(o), std::invalid_argument);
}

TEST(SynthScene, SmoothMotionStaysInTheDepthRangeAndMovesSlowly) {
  SynthSceneOptions o = SmallScene(SynthPreset::kSmooth);
  o.num_frames = 600;  // 10 s
  const SynthScene scene = MakeSynthScene(o);
  double min_z = 1e9, max_z = 0, max_step_deg = 0;
  for (size_t i = 0; i < scene.frames.size(); ++i) {
    const double z = scene.frames[i].cam_from_twin.translation.norm();
    min_z = std::min(min_z, z);
    max_z = std::max(max_z, z);
    if (i > 0)
      max_step_deg = std::max(max_step_deg, RotationDistance(scene.frames[i - 1].cam_from_twin,
                                                             scene.frames[i].cam_from_twin) * 180 / M_PI);
  }
  EXPECT_GT(min_z, 140.0);
  EXPECT_LT(max_z, 260.0);
  EXPECT_GT(max_z - min_z, 60.0);
  EXPECT_LT(max_step_deg, 0.6);
  EXPECT_GT(max_step_deg, 0.05);
  // The fast preset turns several times faster.
  o.preset = SynthPreset::kFast;
  const SynthScene fast = MakeSynthScene(o);
  double fast_step = 0;
  for (size_t i = 1; i < fast.frames.size(); ++i)
    fast_step = std::max(fast_step, RotationDistance(fast.frames[i - 1].cam_from_twin, fast.frames[i].cam_from_twin));
  EXPECT_GT(fast_step * 180 / M_PI, 2.5 * max_step_deg);
}

TEST(SynthRender, GroundTruthProjectionLandsOnTheRenderedOrgan) {
  const SynthScene scene = MakeSynthScene(SmallScene(SynthPreset::kSmooth));
  SynthRenderer renderer(scene);
  for (int index : {0, 14, 29}) {
    const SynthFrame frame = renderer.Render(index);
    ASSERT_EQ(frame.bgr.size(), cv::Size(320, 256));
    EXPECT_GE(GroundTruthIou(scene, frame, index), 0.99) << "frame " << index;
    // The organ is well inside the view and the cavity fills the rest.
    size_t twin = 0, background = 0, none = 0;
    for (int y = 0; y < frame.labels.rows; ++y)
      for (int x = 0; x < frame.labels.cols; ++x) {
        const int16_t l = frame.labels.at<int16_t>(y, x);
        twin += IsTwin(l, scene);
        background += l == kSynthLabelBackground;
        none += l == kSynthLabelNone;
      }
    EXPECT_GT(twin, 0.08 * 320 * 256);
    EXPECT_GT(background, 0.3 * 320 * 256);
    EXPECT_EQ(none, 0u);
  }
}

TEST(SynthRender, OrganColourDiffersFromBackground) {
  const SynthScene scene = MakeSynthScene(SmallScene(SynthPreset::kSmooth));
  SynthRenderer renderer(scene);
  for (int index : {0, 29}) {
    const SynthFrame frame = renderer.Render(index);
    double organ_ratio = 0, bg_ratio = 0;
    int organ_n = 0, bg_n = 0;
    for (int y = 0; y < frame.labels.rows; ++y)
      for (int x = 0; x < frame.labels.cols; ++x) {
        const cv::Vec3b c = frame.bgr.at<cv::Vec3b>(y, x);
        const double ratio = (c[1] + 1.0) / (c[2] + 1.0);  // green / red
        if (frame.labels.at<int16_t>(y, x) == 0) organ_ratio += ratio, ++organ_n;
        if (frame.labels.at<int16_t>(y, x) == kSynthLabelBackground) bg_ratio += ratio, ++bg_n;
      }
    ASSERT_GT(organ_n, 0);
    ASSERT_GT(bg_n, 0);
    EXPECT_LT(organ_ratio / organ_n, bg_ratio / bg_n - 0.15);
  }
}

TEST(SynthRender, SameSeedSameFrameDifferentSeedDifferentFrame) {
  const SynthScene a = MakeSynthScene(SmallScene(SynthPreset::kSmooth));
  SynthSceneOptions other = SmallScene(SynthPreset::kSmooth);
  other.seed = 4;
  const SynthScene b = MakeSynthScene(other);
  SynthRenderer ra(a), ra2(a), rb(b);
  const SynthFrame fa = ra.Render(7), fa2 = ra2.Render(7), fb = rb.Render(7);
  EXPECT_EQ(cv::norm(fa.bgr, fa2.bgr, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fa.bgr, fb.bgr, cv::NORM_L1) / fa.bgr.total(), 10.0);
}

// Sum of squared differences between a patch of `a` at integer centre (x, y) and the bilinear patch of `b`
// centred at (u, v).
double PatchCost(const cv::Mat& a, int x, int y, const cv::Mat& b, double u, double v, int half) {
  cv::Mat other;
  cv::getRectSubPix(b, cv::Size(2 * half + 1, 2 * half + 1), cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                    other);
  return cv::norm(a(cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1)), other, cv::NORM_L2SQR);
}

TEST(SynthRender, TextureMovesRigidlyWithTheOrgan) {
  // Image motion of organ patches between two frames (patch matching) equals the motion predicted by the
  // ground-truth poses: the texture is fixed to the twin, so trackers can follow it.
  SynthSceneOptions o = SmallScene(SynthPreset::kFast);
  o.breathing = true;
  const SynthScene scene = MakeSynthScene(o);
  // Diffuse only: highlights move with the light at the camera, not with the organ.
  SynthRenderOptions clean;
  clean.noise_sigma = 0;
  clean.specular = 0;
  SynthRenderer renderer(scene, clean);
  const int a = 10, b = 12;
  const SynthFrame fa = renderer.Render(a), fb = renderer.Render(b);
  cv::Mat ga, gb;
  cv::cvtColor(fa.bgr, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(fb.bgr, gb, cv::COLOR_BGR2GRAY);
  ga.convertTo(ga, CV_32F);
  gb.convertTo(gb, CV_32F);
  const int half = 7, search = 6;
  const Rigid3 b_from_a = scene.frames[b].cam_from_twin * scene.frames[a].cam_from_twin.Inverse();
  std::vector<double> errors;
  double max_flow = 0;
  for (int y = 20; y < 236; y += 7)
    for (int x = 20; x < 300; x += 7) {
      bool inside = true;
      for (int dy = -half - search; dy <= half + search && inside; ++dy)
        for (int dx = -half - search; dx <= half + search && inside; ++dx)
          inside = fa.labels.at<int16_t>(y + dy, x + dx) == 0;
      if (!inside) continue;
      cv::Scalar mean, stddev;
      cv::meanStdDev(ga(cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1)), mean, stddev);
      if (stddev[0] < 6.0) continue;
      const double z = fa.depth.at<float>(y, x);
      const Eigen::Vector3d p_a((x - scene.camera.cx) / scene.camera.fx * z,
                                (y - scene.camera.cy) / scene.camera.fy * z, z);
      const Eigen::Vector2d expected = scene.camera.ProjectPinhole(b_from_a * p_a) - Eigen::Vector2d(x, y);
      // Integer search, then 0.05 px refinement around the best offset.
      double best = 1e300, bu = 0, bv = 0;
      for (int dv = -search; dv <= search; ++dv)
        for (int du = -search; du <= search; ++du) {
          const double c = PatchCost(ga, x, y, gb, x + du, y + dv, half);
          if (c < best) best = c, bu = du, bv = dv;
        }
      const double iu = bu, iv = bv;
      for (int kv = -20; kv <= 20; ++kv)
        for (int ku = -20; ku <= 20; ++ku) {
          const double c = PatchCost(ga, x, y, gb, x + iu + 0.05 * ku, y + iv + 0.05 * kv, half);
          if (c < best) best = c, bu = iu + 0.05 * ku, bv = iv + 0.05 * kv;
        }
      errors.push_back((Eigen::Vector2d(bu, bv) - expected).norm());
      max_flow = std::max(max_flow, expected.norm());
    }
  ASSERT_GT(errors.size(), 10u);
  std::sort(errors.begin(), errors.end());
  EXPECT_GT(max_flow, 1.0);  // the organ really moved between the frames
  EXPECT_LT(errors[errors.size() / 2], 0.2);
  EXPECT_LT(errors[errors.size() * 9 / 10], 0.5);
}

TEST(SynthRender, OcclusionPresetShowsTheInstrumentInFrontOfTheOrgan) {
  SynthSceneOptions o = SmallScene(SynthPreset::kOcclusion);
  o.breathing = true;
  const SynthScene scene = MakeSynthScene(o);
  EXPECT_FALSE(scene.frames.front().instrument_visible);
  EXPECT_TRUE(scene.frames[15].instrument_visible);
  SynthRenderer renderer(scene);
  const SynthFrame first = renderer.Render(0);
  const SynthFrame middle = renderer.Render(15);
  size_t hidden_twin = 0, instrument = 0;
  const RasterImage alone = Rasterize(scene.camera, scene.frames[15].cam_from_twin, scene.kidney.twin);
  for (int y = 0; y < middle.labels.rows; ++y)
    for (int x = 0; x < middle.labels.cols; ++x) {
      instrument += middle.labels.at<int16_t>(y, x) == kSynthLabelInstrument;
      hidden_twin += middle.labels.at<int16_t>(y, x) == kSynthLabelInstrument && alone.Covered(x, y);
      EXPECT_NE(first.labels.at<int16_t>(y, x), kSynthLabelInstrument);
    }
  EXPECT_GT(instrument, 1000u);
  EXPECT_GT(hidden_twin, 300u);
  EXPECT_GE(GroundTruthIou(scene, middle, 15), 0.99);
  // Breathing moves the organ in the world while the camera is the same function of time.
  EXPECT_GT(TranslationDistance(scene.frames[0].world_from_twin, scene.frames[29].world_from_twin) +
                RotationDistance(scene.frames[0].world_from_twin, scene.frames[29].world_from_twin) * 100,
            0.1);
  // The light dims late in the sequence.
  float min_gain = 1.f;
  for (const auto& f : scene.frames) min_gain = std::min(min_gain, f.light_gain);
  EXPECT_LT(min_gain, 0.7f);
}

TEST(SynthRender, DistortedFramesAgreeWithTheDistortedCamera) {
  SynthSceneOptions o = SmallScene(SynthPreset::kSmooth);
  o.distortion = true;
  const SynthScene scene = MakeSynthScene(o);
  ASSERT_TRUE(scene.camera.HasDistortion());
  SynthRenderer renderer(scene);
  EXPECT_GT(renderer.render_camera().width, scene.camera.width);
  const int index = 10;
  const SynthFrame frame = renderer.Render(index);
  // Interior twin pixels of the pinhole rendering, lifted to the twin and projected with distortion, land on
  // twin labels of the distorted frame.
  const CameraModel pinhole = scene.camera.WithoutDistortion();
  const Rigid3& cam_from_twin = scene.frames[index].cam_from_twin;
  const RasterImage alone = Rasterize(pinhole, cam_from_twin, scene.kidney.twin);
  int checked = 0, hits = 0;
  double max_shift = 0;
  for (int y = 2; y < pinhole.height - 2; y += 3)
    for (int x = 2; x < pinhole.width - 2; x += 3) {
      bool interior = true;
      for (int dy = -2; dy <= 2 && interior; ++dy)
        for (int dx = -2; dx <= 2 && interior; ++dx) interior = alone.Covered(x + dx, y + dy);
      if (!interior) continue;
      const Eigen::Vector3d p = cam_from_twin * *LiftPixel(alone, scene.kidney.twin, x, y);
      const Eigen::Vector2d d = scene.camera.Project(p);
      max_shift = std::max(max_shift, (d - Eigen::Vector2d(x, y)).norm());
      const int u = static_cast<int>(std::lround(d.x())), v = static_cast<int>(std::lround(d.y()));
      if (u < 0 || v < 0 || u >= frame.labels.cols || v >= frame.labels.rows) continue;
      ++checked;
      hits += IsTwin(frame.labels.at<int16_t>(v, u), scene);
    }
  ASSERT_GT(checked, 500);
  EXPECT_GE(static_cast<double>(hits) / checked, 0.995);
  EXPECT_GT(max_shift, 3.0);  // the distortion is real, not negligible
}

TEST(SynthRender, StereoDisparityIsFocalTimesBaselineOverDepth) {
  SynthSceneOptions o = SmallScene(SynthPreset::kStereo);
  o.baseline_mm = 4.5;
  const SynthScene scene = MakeSynthScene(o);
  ASSERT_TRUE(scene.IsStereo());
  EXPECT_NEAR(scene.right_from_left->translation.x(), -4.5, 1e-12);
  SynthRenderOptions clean;
  clean.noise_sigma = 0;
  SynthRenderer renderer(scene, clean);
  const SynthFrame left = renderer.Render(5, SynthView::kLeft);
  const SynthFrame right = renderer.Render(5, SynthView::kRight);
  cv::Mat lg, rg;
  cv::cvtColor(left.bgr, lg, cv::COLOR_BGR2GRAY);
  cv::cvtColor(right.bgr, rg, cv::COLOR_BGR2GRAY);
  lg.convertTo(lg, CV_32F);
  rg.convertTo(rg, CV_32F);
  const double f = scene.camera.fx, B = o.baseline_mm;
  const int half = 6;
  std::vector<double> errors;
  std::vector<double> depth_errors;
  for (int y = 20; y < 236; y += 9)
    for (int x = 40; x < 300; x += 9) {
      if (left.labels.at<int16_t>(y, x) != 0) continue;
      const double z = left.depth.at<float>(y, x);
      const double expected = f * B / z;
      const double xr_expected = x - expected;
      const int xr = static_cast<int>(std::lround(xr_expected));
      if (xr - half - 3 < 0 || xr + half + 3 >= rg.cols || y - half < 0 || y + half >= rg.rows) continue;
      // Patch of constant labels (no silhouette inside), textured enough to match.
      bool flat = true;
      for (int dy = -half; dy <= half && flat; ++dy)
        for (int dx = -half; dx <= half && flat; ++dx) flat = left.labels.at<int16_t>(y + dy, x + dx) == 0;
      if (!flat) continue;
      const cv::Size patch_size(2 * half + 1, 2 * half + 1);
      const cv::Mat patch = lg(cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1));
      cv::Scalar mean, stddev;
      cv::meanStdDev(patch, mean, stddev);
      if (stddev[0] < 5.0) continue;
      // Sub-pixel search along the row of the right image (bilinear patches every 0.05 px over +-1.5 px).
      double best_cost = 1e300, best_offset = 0;
      for (int k = -30; k <= 30; ++k) {
        cv::Mat other;
        cv::getRectSubPix(rg, patch_size, cv::Point2f(static_cast<float>(xr_expected + 0.05 * k), y), other);
        const double cost = cv::norm(patch, other, cv::NORM_L2SQR);
        if (cost < best_cost) best_cost = cost, best_offset = 0.05 * k;
      }
      if (std::abs(best_offset) > 1.45) continue;  // no minimum inside the search range
      errors.push_back(std::abs(best_offset));
      // The right depth buffer at the matching pixel sees the same depth (same point, pure x baseline).
      depth_errors.push_back(std::abs(right.depth.at<float>(y, xr) - z));
    }
  ASSERT_GT(errors.size(), 40u);
  std::sort(errors.begin(), errors.end());
  std::sort(depth_errors.begin(), depth_errors.end());
  // Most patches match at f * B / z; the rest are thrown off by view-dependent highlights (the light moves with
  // the camera).
  EXPECT_LT(errors[errors.size() / 2], 0.15);
  EXPECT_LT(errors[errors.size() * 85 / 100], 0.5);
  EXPECT_LT(depth_errors[depth_errors.size() / 2], 0.5);
}

}  // namespace
}  // namespace twinlabel
