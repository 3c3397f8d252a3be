#include "session/view_crop.h"

#include <gtest/gtest.h>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

CameraModel TestCamera() {
  return *CameraModel::FromK((Eigen::Matrix3d() << 500, 0, 319.5, 0, 510, 255.5, 0, 0, 1).finished(), 640, 512);
}

PatientTwin BoxTwin() {
  PatientTwin twin;
  TwinStructure s;
  s.name = "box";
  s.mesh = MakeBox(Eigen::Vector3d(40, 20, 1e-3));  // a thin plate facing the camera
  twin.structures.push_back(s);
  return twin;
}

Rigid3 At(double x, double y, double z) {
  Rigid3 pose;
  pose.translation = Eigen::Vector3d(x, y, z);
  return pose;
}

TEST(ViewCrop, BoxOfAPlateIsItsProjection) {
  const CameraModel cam = TestCamera();
  auto box = ProjectedTwinBox(BoxTwin(), At(10, -5, 200), cam);
  ASSERT_TRUE(box.has_value());
  // x from (10 -+ 20) / 200 * 500 + 319.5, y from (-5 -+ 10) / 200 * 510 + 255.5.
  EXPECT_NEAR(box->x0, 319.5 - 25, 0.1);
  EXPECT_NEAR(box->x1, 319.5 + 75, 0.1);
  EXPECT_NEAR(box->y0, 255.5 - 38.25, 0.1);
  EXPECT_NEAR(box->y1, 255.5 + 12.75, 0.1);
}

TEST(ViewCrop, ClippedToTheImageAndNothingBehindTheCamera) {
  const CameraModel cam = TestCamera();
  auto clipped = ProjectedTwinBox(BoxTwin(), At(120, 0, 200), cam);  // right edge beyond the image
  ASSERT_TRUE(clipped.has_value());
  EXPECT_DOUBLE_EQ(clipped->x1, 639.5);
  EXPECT_FALSE(ProjectedTwinBox(BoxTwin(), At(0, 0, -200), cam).has_value());
  EXPECT_FALSE(ProjectedTwinBox(BoxTwin(), At(5000, 0, 200), cam).has_value());
  PatientTwin hidden = BoxTwin();
  hidden.structures[0].visible = false;
  EXPECT_FALSE(ProjectedTwinBox(hidden, At(0, 0, 200), cam).has_value());
}

TEST(ViewCrop, FitCentresTheBoxWithItsMargin) {
  const PixelBox box{100, 200, 199, 249};  // 99 x 49 px
  const ViewFit fit = FitBoxInCanvas(box, 800, 600, 0.5);
  // Grown by 50 % each side: 198 x 98 px; width limits: 800 / 198.
  EXPECT_NEAR(fit.zoom, 800.0 / 198.0, 1e-4);
  // The box centre lands on the canvas centre (within the pan's rounding to whole pixels).
  const double cx = fit.pan_x + (0.5 * (box.x0 + box.x1) + 0.5) * fit.zoom;
  const double cy = fit.pan_y + (0.5 * (box.y0 + box.y1) + 0.5) * fit.zoom;
  EXPECT_NEAR(cx, 400, 1.0);
  EXPECT_NEAR(cy, 300, 1.0);
  EXPECT_FLOAT_EQ(FitBoxInCanvas({10, 10, 11, 11}, 800, 600).zoom, 8.0f);  // capped
}

}  // namespace
}  // namespace twinlabel
