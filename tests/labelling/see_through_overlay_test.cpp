// The review overlay shows a tumour inside the parenchyma through it, with per-structure opacities.
#include "labelling/see_through_overlay.h"

#include <gtest/gtest.h>

#include "core/mesh_primitives.h"
#include "core/rasterizer.h"

namespace twinlabel {
namespace {

PatientTwin OrganWithInnerTumour() {
  PatientTwin twin;
  TwinStructure organ;
  organ.name = "parenchyma";
  organ.role = StructureRole::kParenchyma;
  organ.mesh = MakeEllipsoid(Eigen::Vector3d(40, 30, 25), 12);
  organ.color = Eigen::Vector3f(1, 0, 0);
  organ.opacity = 0.5f;
  twin.structures.push_back(organ);
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeUvSphere(8, 32, 16);  // at the organ's centre: entirely inside
  tumour.color = Eigen::Vector3f(0, 1, 0);
  tumour.opacity = 1.0f;
  twin.structures.push_back(tumour);
  return twin;
}

TEST(SeeThroughOverlay, TheInnerTumourShowsThroughTheParenchyma) {
  const PatientTwin twin = OrganWithInnerTumour();
  Eigen::Matrix3d K;
  K << 200, 0, 79.5, 0, 200, 63.5, 0, 0, 1;
  const CameraModel camera = CameraModel::FromK(K, 160, 128).value();
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 200));
  const cv::Mat grey(128, 160, CV_8UC3, cv::Scalar(100, 100, 100));
  const cv::Point centre(80, 64), organ_only(80 + 30, 64);  // tumour radius 8 px, organ 40 px across x
  OverlayStyle style;
  style.contour = false;

  cv::Mat depth_only = grey.clone();
  CompositeOverlay(Rasterize(camera, pose, twin), twin, style, depth_only);
  EXPECT_EQ(depth_only.at<cv::Vec3b>(centre), depth_only.at<cv::Vec3b>(organ_only));  // the tumour is hidden

  cv::Mat see = grey.clone();
  RasterImage scratch;
  const std::vector<int> order = SeeThroughOrder(twin, {});
  ASSERT_EQ(order, (std::vector<int>{0, 1}));
  CompositeSeeThrough(camera, pose, twin, order, style, &scratch, see);
  EXPECT_GT(see.at<cv::Vec3b>(centre)[1], see.at<cv::Vec3b>(organ_only)[1] + 30);  // green shows through
  EXPECT_EQ(see.at<cv::Vec3b>(organ_only), depth_only.at<cv::Vec3b>(organ_only));

  // Opacity 0 for the tumour hides it again; the parenchyma's own override changes its blend.
  auto overrides = ParseOpacityOverrides("tumour=0,parenchyma=1");
  ASSERT_TRUE(overrides.ok()) << overrides.status().message();
  auto display = TwinWithOpacities(twin, *overrides);
  ASSERT_TRUE(display.ok());
  cv::Mat hidden = grey.clone();
  CompositeSeeThrough(camera, pose, *display, order, style, &scratch, hidden);
  EXPECT_EQ(hidden.at<cv::Vec3b>(centre), hidden.at<cv::Vec3b>(organ_only));
  EXPECT_GT(hidden.at<cv::Vec3b>(organ_only)[2], see.at<cv::Vec3b>(organ_only)[2]);  // more red

  // The legend darkens the bottom-right corner.
  cv::Mat legend = grey.clone();
  DrawLegend(twin, order, legend);
  EXPECT_LT(legend.at<cv::Vec3b>(125, 157)[0], 60);
}

TEST(SeeThroughOverlay, BadOpacitiesAreRefused) {
  EXPECT_FALSE(ParseOpacityOverrides("tumour").ok());
  EXPECT_FALSE(ParseOpacityOverrides("tumour=1.5").ok());
  EXPECT_FALSE(ParseOpacityOverrides("tumour=abc").ok());
  EXPECT_FALSE(ParseOpacityOverrides("=0.5").ok());
  auto unknown = TwinWithOpacities(OrganWithInnerTumour(), {{"spleen", 0.5f}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("spleen"), std::string::npos);
}

}  // namespace
}  // namespace twinlabel
