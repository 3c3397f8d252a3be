// Tracking accuracy on the synthetic kidney scenes of `twinlabel synth` (the procedural twin in a textured
// cavity, lit from the camera, with sensor noise): keyframes 300 frames apart at 60 fps, as the tracking issue
// asks. Frames are rendered in memory: the smooth preset at the demo's 640x512 (at 320x256 the kidney covers so
// few pixels that the rotation about its long axis is only good to 1.3 degrees mean), the others at 320x256 to
// keep the suite's run time down.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tests/tracking/tracking_scene.h"
#include "tracking/pose_propagation.h"

namespace twinlabel {
namespace {

constexpr int kFrames = 301;

struct RenderedScene {
  SynthScene scene;
  std::vector<cv::Mat> grey;
  std::vector<Rigid3> gt;
  std::vector<bool> instrument;
};

RenderedScene Render(SynthPreset preset, uint32_t seed, int width = 320, int height = 256) {
  SynthSceneOptions o;
  o.preset = preset;
  o.num_frames = kFrames;
  o.width = width;
  o.height = height;
  o.fps = 60.0;
  o.seed = seed;
  RenderedScene r{MakeSynthScene(o), {}, {}, {}};
  SynthRenderer renderer(r.scene);
  for (int i = 0; i < kFrames; ++i) {
    const SynthFrame frame = renderer.Render(i);
    cv::Mat grey;
    cv::cvtColor(frame.bgr, grey, cv::COLOR_BGR2GRAY);
    r.grey.push_back(grey);
    r.gt.push_back(r.scene.frames[static_cast<size_t>(i)].cam_from_twin);
    r.instrument.push_back(r.scene.frames[static_cast<size_t>(i)].instrument_visible);
  }
  return r;
}

struct Figures {
  double mean_mm = 0, max_mm = 0, mean_deg = 0, max_deg = 0;
  int frames = 0, low_quality = 0, bad_and_confident = 0;
};

Figures Track(const RenderedScene& r, const char* name) {
  const FrameSource frames = [&r](int64_t i) -> StatusOr<cv::Mat> {
    if (i < 0 || i >= kFrames) return Status::Error("frame out of range");
    return r.grey[static_cast<size_t>(i)];
  };
  const auto t0 = std::chrono::steady_clock::now();
  const IntervalTrackingResult result = TrackInterval(frames, 0, r.gt.front(), kFrames - 1, r.gt.back(),
                                                      r.scene.camera, r.scene.kidney.twin, PropagationOptions());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(result.status.ok()) << result.status.message();
  EXPECT_EQ(result.fusion.poses.size(), static_cast<size_t>(kFrames - 2)) << name;
  Figures f;
  for (const PropagatedPose& p : result.fusion.poses) {
    const Rigid3& truth = r.gt[static_cast<size_t>(p.index)];
    const double e = testing::VertexError(r.scene.kidney.twin, p.cam_from_twin, truth)[0];
    const double deg = RotationDistance(p.cam_from_twin, truth) * 180.0 / M_PI;
    const bool low = p.quality.confidence < 0.3 || p.provenance == PoseProvenance::kInterpolated;
    f.mean_mm += e;
    f.max_mm = std::max(f.max_mm, e);
    f.mean_deg += deg;
    f.max_deg = std::max(f.max_deg, deg);
    f.low_quality += low ? 1 : 0;
    f.bad_and_confident += (e > 5.0 && !low) ? 1 : 0;
    ++f.frames;
  }
  if (f.frames > 0) {
    f.mean_mm /= f.frames;
    f.mean_deg /= f.frames;
  }
  std::printf("[ figures  ] synth kidney %s %dx%d, keyframes 0/%d: %d frames, vertex error mean %.3f mm max %.3f mm, "
              "rotation mean %.3f deg max %.3f deg, %d low-quality, %d off > 5 mm yet confident; %.1f s, %.0f frames/s "
              "(both directions)\n",
              name, r.scene.camera.width, r.scene.camera.height, kFrames - 1, f.frames, f.mean_mm, f.max_mm, f.mean_deg, f.max_deg, f.low_quality,
              f.bad_and_confident, seconds, 2.0 * (kFrames - 1) / seconds);
  return f;
}

TEST(SynthKidneyTracking, SmoothPresetWithin2mmAnd1Degree) {
  const Figures f = Track(Render(SynthPreset::kSmooth, 1, 640, 512), "smooth");
  EXPECT_LE(f.mean_mm, 2.0);
  EXPECT_LE(f.mean_deg, 1.0);
  EXPECT_EQ(f.bad_and_confident, 0);
}

TEST(SynthKidneyTracking, FastPresetWithin3mmAnd1Degree) {
  const Figures f = Track(Render(SynthPreset::kFast, 2), "fast");
  EXPECT_LE(f.mean_mm, 3.0);
  EXPECT_LE(f.mean_deg, 1.0);
  EXPECT_EQ(f.bad_and_confident, 0);
}

TEST(SynthKidneyTracking, OcclusionPresetIsAccurateOrFlagged) {
  const RenderedScene r = Render(SynthPreset::kOcclusion, 3);
  int occluded = 0;
  for (bool v : r.instrument) occluded += v ? 1 : 0;
  ASSERT_GT(occluded, 20) << "the preset should show the instrument";
  const Figures f = Track(r, "occlusion");
  EXPECT_EQ(f.bad_and_confident, 0) << "every frame off by more than 5 mm must carry low quality";
}

}  // namespace
}  // namespace twinlabel
