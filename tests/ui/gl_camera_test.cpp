#include "ui/gl_camera.h"

#include <gtest/gtest.h>

#include <random>

namespace twinlabel::ui {
namespace {

TEST(GlCamera, ClipCoordinatesLandOnProjectPinholePixels) {
  CameraModel cam = *CameraModel::FromK((Eigen::Matrix3d() << 520, 0, 318.3, 0, 530, 251.7, 0, 0, 1).finished(),
                                        640, 512);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-60, 60), z(50, 400);
  const Eigen::Matrix4d clip_from_cam = GlClipFromCam(cam, 1.0, 1000.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
    const Eigen::Vector4d clip = clip_from_cam * p.homogeneous();
    const Eigen::Vector2d expected = cam.ProjectPinhole(p);
    const Eigen::Vector2d got = PixelFromClip(cam, clip);
    EXPECT_NEAR(got.x(), expected.x(), 1e-9);
    EXPECT_NEAR(got.y(), expected.y(), 1e-9);
    const double z_ndc = clip.z() / clip.w();
    EXPECT_GT(z_ndc, -1.0);
    EXPECT_LT(z_ndc, 1.0);
  }
}

TEST(GlCamera, NearAndFarMapToDepthRangeEnds) {
  CameraModel cam = *CameraModel::FromK((Eigen::Matrix3d() << 500, 0, 320, 0, 500, 240, 0, 0, 1).finished(), 640, 480);
  const Eigen::Matrix4d m = GlClipFromCam(cam, 2.0, 500.0);
  const Eigen::Vector4d n = m * Eigen::Vector4d(0, 0, 2.0, 1), f = m * Eigen::Vector4d(0, 0, 500.0, 1);
  EXPECT_NEAR(n.z() / n.w(), -1.0, 1e-12);
  EXPECT_NEAR(f.z() / f.w(), 1.0, 1e-12);
  // The pixel at the principal point is the GL window point (cx + 0.5, cy + 0.5).
  const Eigen::Vector4d c = m * Eigen::Vector4d(0, 0, 100.0, 1);
  EXPECT_NEAR((c.x() / c.w() + 1) * 0.5 * 640, 320.5, 1e-9);
  EXPECT_NEAR((c.y() / c.w() + 1) * 0.5 * 480, 240.5, 1e-9);
  EXPECT_THROW(GlClipFromCam(cam, 0.0, 10.0), std::invalid_argument);
}

TEST(GlCamera, ClipFromTwinComposesThePose) {
  CameraModel cam = *CameraModel::FromK((Eigen::Matrix3d() << 500, 0, 320, 0, 500, 240, 0, 0, 1).finished(), 640, 480);
  const Rigid3 cam_from_twin(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())),
                             Eigen::Vector3d(5, -3, 150));
  const Eigen::Vector3d p_twin(10, 4, -7);
  const Eigen::Vector4d clip = GlClipFromTwin(cam, cam_from_twin, 1, 1000).cast<double>() * p_twin.homogeneous();
  const Eigen::Vector2d expected = cam.ProjectPinhole(cam_from_twin * p_twin);
  EXPECT_NEAR(PixelFromClip(cam, clip).x(), expected.x(), 1e-3);
  EXPECT_NEAR(PixelFromClip(cam, clip).y(), expected.y(), 1e-3);
}

}  // namespace
}  // namespace twinlabel::ui
