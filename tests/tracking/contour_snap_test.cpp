#include "tracking/contour_snap.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tests/tracking/tracking_scene.h"
#include "tracking/registration_metrics.h"
#include "tracking/twin_view.h"

namespace twinlabel {
namespace {

using testing::MakeTrackingScene;
using testing::TrackingSceneOptions;

// Intersection over union of the twin's silhouettes at two poses.
double SilhouetteIou(const CameraModel& camera, const PatientTwin& twin, const Rigid3& a, const Rigid3& b) {
  TwinViewOptions o;
  o.erode_px = 0;
  TwinView view(camera, twin, o);
  view.Render(a);
  const cv::Mat ma = view.FeatureMask();
  view.Render(b);
  const cv::Mat mb = view.FeatureMask();
  const double inter = cv::countNonZero(ma & mb), uni = cv::countNonZero(ma | mb);
  return uni > 0 ? inter / uni : 0.0;
}

struct Offset {
  double deg;
  Eigen::Vector3d axis;
  Eigen::Vector3d t_mm;
};

Rigid3 Apply(const Rigid3& truth, const Offset& o) {
  // The offset about the twin's own centre (as a rough manual pose would be), with a fixed 5 mm / 5 deg size.
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(o.deg * M_PI / 180, o.axis.normalized())), o.t_mm);
  return truth * delta;
}

// Snaps from 5 mm / 5 deg offsets on rendered frames of the synthetic kidney scene (textured kidney, vessels and
// cavity, sensor noise, exact poses).
void RunSnaps(bool distortion) {
  SynthSceneOptions so;
  so.num_frames = 40;
  so.seed = 5;
  so.distortion = distortion;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  const Offset offsets[] = {{5, {1, 0, 0}, Eigen::Vector3d(5, 0, 0)},
                            {5, {0, 1, 1}, Eigen::Vector3d(0, -3, 4)},
                            {5, {1, -1, 0}, Eigen::Vector3d(3, 4, 0)},
                            {5, {0, 0, 1}, Eigen::Vector3d(-4, 0, -3)}};
  double sum_before = 0, sum_after = 0;
  int n = 0;
  for (int frame : {5, 20, 35}) {
    const SynthFrame image = renderer.Render(frame);
    const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
    for (const Offset& o : offsets) {
      const Rigid3 init = Apply(truth, o);
      auto r = SnapContour(image.bgr, scene.camera, twin, init);
      ASSERT_TRUE(r.ok()) << r.status().message();
      const double before = MeanVertexError(kidney, init, truth);
      const double after = MeanVertexError(kidney, r->cam_from_twin, truth);
      const double iou_before = SilhouetteIou(scene.camera, twin, init, truth);
      const double iou_after = SilhouetteIou(scene.camera, twin, r->cam_from_twin, truth);
      std::printf("[ contour snap%s ] frame %d: mean vertex error %.2f -> %.2f mm, silhouette IoU %.3f -> %.3f, edge "
                  "RMS %.2f -> %.2f px, %d/%d matched, %d rounds\n",
                  distortion ? " distorted" : "", frame, before, after, iou_before, iou_after, r->rms_before_px,
                  r->rms_px, r->matched, r->sampled, r->rounds);
      sum_before += before;
      sum_after += after;
      ++n;
      // Measured without distortion: 5.2-5.7 mm -> 0.11-1.03 mm, mean 0.26 (1.1-1.7 mm before the snap measured from
      // the silhouette's boundary, ContourSnapOptions::rim_offset_px).
      EXPECT_GT(before, 5.0);
      EXPECT_LT(after, 0.45 * before);
      EXPECT_GT(iou_after, iou_before);
      EXPECT_GT(iou_after, 0.97);  // measured 0.980-0.989
      EXPECT_LT(r->rms_px, 2.0);
    }
  }
  std::printf("[ contour snap%s ] mean over %d starts: %.2f -> %.2f mm\n", distortion ? " distorted" : "", n,
              sum_before / n, sum_after / n);
  EXPECT_LT(sum_after / n, 2.0);
}

TEST(ContourSnap, ConvergesFrom5mm5degOffsets) { RunSnaps(false); }

TEST(ContourSnap, ConvergesThroughLensDistortion) { RunSnaps(true); }

TEST(ContourSnap, StereoPairUsesBothViews) {
  SynthSceneOptions so;
  so.preset = SynthPreset::kStereo;
  so.num_frames = 40;
  so.seed = 5;
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  const Calibration calibration = scene.MakeCalibration();
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& kidney = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  const Offset offsets[] = {{5, {1, 0, 0}, Eigen::Vector3d(5, 0, 0)}, {5, {0, 1, 1}, Eigen::Vector3d(0, -3, 4)},
                            {5, {0, 0, 1}, Eigen::Vector3d(-4, 0, -3)}};
  double sum_before = 0, sum_mono = 0, sum_stereo = 0;
  int n = 0;
  for (int frame : {10, 30}) {
    const SynthFrame left = renderer.Render(frame, SynthView::kLeft);
    const SynthFrame right = renderer.Render(frame, SynthView::kRight);
    const Rigid3 truth = scene.frames[static_cast<size_t>(frame)].cam_from_twin;
    for (const Offset& o : offsets) {
      const Rigid3 init = Apply(truth, o);
      auto stereo = SnapContourStereo(left.bgr, right.bgr, calibration, twin, init);
      ASSERT_TRUE(stereo.ok()) << stereo.status().message();
      auto mono = SnapContour(left.bgr, scene.camera, twin, init);
      ASSERT_TRUE(mono.ok()) << mono.status().message();
      const double before = MeanVertexError(kidney, init, truth);
      const double after = MeanVertexError(kidney, stereo->cam_from_twin, truth);
      const double after_mono = MeanVertexError(kidney, mono->cam_from_twin, truth);
      std::printf("[ contour snap stereo ] frame %d: %.2f -> %.2f mm (left view alone %.2f mm), %d/%d matched in both "
                  "views\n",
                  frame, before, after, after_mono, stereo->matched, stereo->sampled);
      EXPECT_GT(stereo->sampled, mono->sampled);  // contour points from both views
      EXPECT_LT(after, 0.45 * before);
      sum_before += before;
      sum_mono += after_mono;
      sum_stereo += after;
      ++n;
    }
  }
  std::printf("[ contour snap stereo ] mean over %d starts: %.2f -> %.2f mm (left view alone %.2f mm)\n", n,
              sum_before / n, sum_stereo / n, sum_mono / n);
  Calibration mono_calibration = calibration;
  mono_calibration.right.reset();
  const SynthFrame left = renderer.Render(10, SynthView::kLeft);
  EXPECT_FALSE(SnapContourStereo(left.bgr, left.bgr, mono_calibration, twin, scene.frames[10].cam_from_twin).ok());
}

// From 5 mm / 5 deg offsets on several scenes (seeds, frames; the seed-4 stereo scene's left view is the one where
// the snap once matched the edges with the rotation 6-16 deg off): the rotation after the snap is never worse than
// the start by more than the start's own 5 deg, and the snap says when the rotation is weakly constrained.
TEST(ContourSnap, RotationOverSeveralSeedsNeverFarWorseThanTheStart) {
  const Offset offsets[] = {{5, {1, 0, 0}, Eigen::Vector3d(5, 0, 0)},
                            {5, {0, 1, 1}, Eigen::Vector3d(0, -3, 4)},
                            {5, {1, 1, 0}, Eigen::Vector3d(3, -4, 0)},
                            {5, {0, 0, 1}, Eigen::Vector3d(-4, 0, -3)}};
  struct Scene {
    SynthPreset preset;
    uint32_t seed;
    int frame;
  };
  const Scene scenes[] = {{SynthPreset::kStereo, 4, 3}, {SynthPreset::kStereo, 4, 9}, {SynthPreset::kSmooth, 1, 5},
                          {SynthPreset::kSmooth, 2, 20}, {SynthPreset::kSmooth, 3, 12}, {SynthPreset::kSmooth, 6, 30}};
  double worst_after = 0, worst_single = 0, sum_before = 0, sum_after = 0, sum_single = 0;
  int n = 0;
  for (const Scene& sc : scenes) {
    SynthSceneOptions so;
    so.preset = sc.preset;
    so.num_frames = 40;
    so.seed = sc.seed;
    const SynthScene scene = MakeSynthScene(so);
    SynthRenderer renderer(scene);
    const PatientTwin& twin = scene.kidney.twin;
    const SynthFrame image = renderer.Render(sc.frame);
    const Rigid3 truth = scene.frames[static_cast<size_t>(sc.frame)].cam_from_twin;
    for (const Offset& o : offsets) {
      const Rigid3 init = Apply(truth, o);
      auto r = SnapContour(image.bgr, scene.camera, twin, init);
      ASSERT_TRUE(r.ok()) << r.status().message();
      // The single snap of the search schedule alone (no translation-first candidates), for comparison.
      ContourSnapOptions single_options;
      single_options.translation_first_px.clear();
      auto single = SnapContour(image.bgr, scene.camera, twin, init, single_options);
      ASSERT_TRUE(single.ok()) << single.status().message();
      const double before = RotationDistance(init, truth) * 180 / M_PI;
      const double after = RotationDistance(r->cam_from_twin, truth) * 180 / M_PI;
      const double after_single = RotationDistance(single->cam_from_twin, truth) * 180 / M_PI;
      const Eigen::Vector3d ray = truth.translation.normalized();
      std::printf("[ contour snap rotation ] %s seed %u frame %2d: rotation %.2f -> %.2f deg (single snap %.2f), "
                  "translation %.2f -> %.2f mm, edge RMS %.2f -> %.2f px; weakest rotation sigma %.2f deg, |axis . "
                  "view ray| %.2f\n",
                  sc.preset == SynthPreset::kStereo ? "stereo" : "smooth", sc.seed, sc.frame, before, after, after_single,
                  TranslationDistance(init, truth), TranslationDistance(r->cam_from_twin, truth), r->rms_before_px,
                  r->rms_px, r->weakest_rotation_sigma_deg, std::abs(r->weakest_rotation_axis.dot(ray)));
      EXPECT_LT(after, 2 * before) << "seed " << sc.seed << " frame " << sc.frame;
      EXPECT_GT(r->weakest_rotation_sigma_deg, 0.0);
      worst_after = std::max(worst_after, after);
      worst_single = std::max(worst_single, after_single);
      sum_before += before;
      sum_after += after;
      sum_single += after_single;
      ++n;
    }
  }
  std::printf("[ contour snap rotation ] %d starts: mean rotation error %.2f -> %.2f deg, worst %.2f deg (single snap: "
              "mean %.2f, worst %.2f deg)\n",
              n, sum_before / n, sum_after / n, worst_after, sum_single / n, worst_single);
  EXPECT_LT(sum_after / n, sum_before / n);
  EXPECT_LT(sum_after / n, sum_single / n);
}

TEST(ContourSnap, RefusesBadInputAndAnOutOfViewTwin) {
  TrackingSceneOptions so;
  so.frames = 1;
  const auto scene = MakeTrackingScene(so);
  EXPECT_FALSE(SnapContour(cv::Mat(), scene.camera, scene.twin, scene.gt[0]).ok());
  EXPECT_FALSE(SnapContour(scene.frames[0](cv::Rect(0, 0, 100, 100)).clone(), scene.camera, scene.twin, scene.gt[0]).ok());
  const Rigid3 away(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -200));
  auto r = SnapContour(scene.frames[0], scene.camera, scene.twin, away);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not in the image"), std::string::npos) << r.status().message();
  // A flat image has no edges to snap to.
  const cv::Mat flat(scene.frames[0].size(), CV_8U, cv::Scalar(90));
  EXPECT_FALSE(SnapContour(flat, scene.camera, scene.twin, scene.gt[0]).ok());
}

}  // namespace
}  // namespace twinlabel
