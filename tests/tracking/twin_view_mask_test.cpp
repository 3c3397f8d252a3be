// TwinView's feature mask through a distorted lens at full resolution (the contour snap's view): it is the pinhole
// rendering looked up through the lens at every raw pixel, it is zero outside the box FeatureMaskInto reports (only
// the lens map's tiles that can reach the rendered pixels are remapped), a reused buffer is not reallocated, and a
// view that skips the exact resolve gives the same mask and lifts.
#include <gtest/gtest.h>

#include <cmath>

#include "assets/synth_scene.h"
#include "core/rasterizer.h"
#include "tracking/twin_view.h"

namespace twinlabel {
namespace {

// The mask computed independently: each raw pixel's pinhole pixel (nearest), covered in the pinhole rendering.
cv::Mat ExpectedMask(const CameraModel& camera, const PatientTwin& twin, const Rigid3& pose) {
  const CameraModel pinhole = camera.WithoutDistortion();
  const RasterImage r = Rasterize(pinhole, pose, twin);
  cv::Mat mask(camera.height, camera.width, CV_8U, cv::Scalar(0));
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d pin = camera.UndistortPixel(Eigen::Vector2d(x, y));
      if (!pin.allFinite()) continue;
      const long px = std::lround(pin.x()), py = std::lround(pin.y());
      if (px < 0 || py < 0 || px >= r.width || py >= r.height) continue;
      if (r.Covered(static_cast<int>(px), static_cast<int>(py))) mask.at<uint8_t>(y, x) = 255;
    }
  return mask;
}

TEST(TwinViewMask, TheMaskIsTheRenderingThroughTheLensAndZeroOutsideItsBox) {
  SynthSceneOptions so;
  so.num_frames = 20;
  so.width = 320;
  so.height = 256;
  so.seed = 5;
  so.distortion = true;
  const SynthScene scene = MakeSynthScene(so);
  ASSERT_TRUE(scene.camera.HasDistortion());
  const PatientTwin& twin = scene.kidney.twin;
  TwinViewOptions o;
  o.raster_scale = 1.0;
  o.erode_px = 0;
  TwinView exact(scene.camera, twin, o), fast(scene.camera, twin, o);
  fast.SkipExactResolve();
  std::vector<Rigid3> poses;
  for (int frame : {0, 10, 19}) poses.push_back(scene.frames[static_cast<size_t>(frame)].cam_from_twin);
  Rigid3 aside = poses[0];  // half out of the image, into the lens's strongest corner
  aside.translation.x() += 0.5 * aside.translation.z();
  aside.translation.y() += 0.4 * aside.translation.z();
  poses.push_back(aside);
  cv::Mat reused;
  const uchar* buffer = nullptr;
  for (size_t k = 0; k < poses.size(); ++k) {
    SCOPED_TRACE("pose " + std::to_string(k));
    exact.Render(poses[k]);
    fast.Render(poses[k]);
    cv::Rect box;
    fast.FeatureMaskInto(&reused, &box);
    if (buffer) EXPECT_EQ(reused.data, buffer) << "the buffer was reallocated";
    buffer = reused.data;
    const cv::Mat expected = ExpectedMask(scene.camera, twin, poses[k]);
    ASSERT_GT(cv::countNonZero(expected), 2000);
    // Nearest-pixel lookups may round differently where the lens map is a hair from a pixel boundary.
    EXPECT_LE(cv::countNonZero(reused != expected), 3);
    EXPECT_EQ(cv::countNonZero(exact.FeatureMask() != reused), 0);
    cv::Mat outside = expected.clone();
    outside(box).setTo(0);
    EXPECT_EQ(cv::countNonZero(outside), 0) << "covered raw pixels outside the reported box";
    outside = reused.clone();
    outside(box).setTo(0);
    EXPECT_EQ(cv::countNonZero(outside), 0);
    int lifted = 0;
    for (int y = 1; y < scene.camera.height; y += 5)
      for (int x = 2; x < scene.camera.width; x += 5) {
        const cv::Point2f at(static_cast<float>(x), static_cast<float>(y));
        const auto a = exact.Lift(at), b = fast.Lift(at);
        ASSERT_EQ(a.has_value(), b.has_value()) << x << "," << y;
        if (!a) continue;
        ++lifted;
        EXPECT_EQ(*a, *b) << x << "," << y;
      }
    EXPECT_GT(lifted, 50);
  }
  // Nothing in view: an empty mask and box.
  Rigid3 behind = poses[0];
  behind.translation.z() = -500;
  fast.Render(behind);
  cv::Rect box(1, 1, 1, 1);
  fast.FeatureMaskInto(&reused, &box);
  EXPECT_EQ(cv::countNonZero(reused), 0);
  EXPECT_TRUE(box.empty());
}

}  // namespace
}  // namespace twinlabel
