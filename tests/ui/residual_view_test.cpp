#include "ui/residual_view.h"

#include <gtest/gtest.h>

#include "core/mesh_primitives.h"

namespace twinlabel::ui {
namespace {

// A sphere whose +x half is red and the rest blue, seen from +x and from -x.
TEST(ResidualView, ShowsTheColouredSideThatFacesTheCamera) {
  TriangleMesh sphere = MakeUvSphere(20.0, 48, 24);
  for (auto& p : sphere.positions) {
    sphere.colors.push_back(p.x() > 0 ? Eigen::Vector3f(1, 0, 0) : Eigen::Vector3f(0, 0, 1));
    p += Eigen::Vector3f(10, -5, 300);  // anywhere: the view centres on the mesh
  }
  auto dominant = [](const cv::Mat& bgra) {
    double red = 0, blue = 0;
    int covered = 0;
    for (int y = 0; y < bgra.rows; ++y)
      for (int x = 0; x < bgra.cols; ++x) {
        const cv::Vec4b v = bgra.at<cv::Vec4b>(y, x);
        if (v == cv::Vec4b(40, 36, 34, 255)) continue;
        ++covered;
        red += v[2];
        blue += v[0];
      }
    return std::make_tuple(covered, red, blue);
  };
  OrbitView from_plus_x;  // the camera looks along +z; a yaw of 90 deg turns +x towards it
  from_plus_x.yaw_deg = 90;
  from_plus_x.pitch_deg = 0;
  OrbitView from_minus_x = from_plus_x;
  from_minus_x.yaw_deg = -90;
  const cv::Mat a = RenderOrbitView(sphere, from_plus_x, 96, 96);
  const cv::Mat b = RenderOrbitView(sphere, from_minus_x, 96, 96);
  ASSERT_EQ(a.type(), CV_8UC4);
  const auto [covered_a, red_a, blue_a] = dominant(a);
  const auto [covered_b, red_b, blue_b] = dominant(b);
  // The view is fitted to the bounding box's sphere (radius 20 sqrt 3): the sphere covers about a fifth of it.
  EXPECT_GT(covered_a, 96 * 96 / 5);
  EXPECT_GT(covered_b, 96 * 96 / 5);
  EXPECT_GT(red_a, 5 * blue_a);
  EXPECT_GT(blue_b, 5 * red_b);
}

TEST(ResidualView, EmptyMeshGivesTheBackgroundAndDragsTurnTheView) {
  const cv::Mat empty = RenderOrbitView(TriangleMesh(), OrbitView(), 32, 24);
  EXPECT_EQ(empty.cols, 32);
  EXPECT_EQ(empty.rows, 24);
  for (int y = 0; y < empty.rows; ++y)
    for (int x = 0; x < empty.cols; ++x) ASSERT_EQ(empty.at<cv::Vec4b>(y, x), cv::Vec4b(40, 36, 34, 255));
  OrbitView v;
  v.yaw_deg = 0;
  v.pitch_deg = 0;
  OrbitByDrag(v, 20, 400);
  EXPECT_DOUBLE_EQ(v.yaw_deg, 10.0);
  EXPECT_DOUBLE_EQ(v.pitch_deg, 89.0);  // clamped
}

}  // namespace
}  // namespace twinlabel::ui
