// Back-face culling in TwinView (EnableBackfaceCulling): on the synthetic twin, whose structures are all closed and
// wound outward, the culled rendering gives the same mask, coverage and lifted points as drawing both sides, and a
// twin cut by the near plane (the camera pushed into it) is drawn with both sides again, as without culling.
#include "tracking/twin_view.h"

#include <gtest/gtest.h>

#include "assets/synth_scene.h"

namespace twinlabel {
namespace {

void ExpectSameView(TwinView& both, TwinView& culled, const Rigid3& pose, const CameraModel& camera) {
  both.Render(pose);
  culled.Render(pose);
  EXPECT_EQ(both.CoveredPixels(), culled.CoveredPixels());
  const cv::Mat a = both.FeatureMask(), b = culled.FeatureMask();
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  int lifted = 0;
  for (int y = 2; y < camera.height; y += 7) {
    for (int x = 3; x < camera.width; x += 7) {
      const auto pa = both.Lift(cv::Point2f(static_cast<float>(x), static_cast<float>(y)));
      const auto pb = culled.Lift(cv::Point2f(static_cast<float>(x), static_cast<float>(y)));
      ASSERT_EQ(pa.has_value(), pb.has_value()) << x << "," << y;
      if (!pa) continue;
      ++lifted;
      EXPECT_EQ(*pa, *pb) << x << "," << y;
    }
  }
  EXPECT_GT(lifted, 50);
}

TEST(TwinViewCulling, SameRenderingAsBothSidesAndBothSidesWhenTheNearPlaneCuts) {
  SynthSceneOptions so;
  so.num_frames = 20;
  so.width = 320;
  so.height = 256;
  so.seed = 3;
  const SynthScene scene = MakeSynthScene(so);
  const PatientTwin& twin = scene.kidney.twin;
  TwinViewOptions o;
  o.raster_scale = 1.0;
  o.erode_px = 0;
  TwinView both(scene.camera, twin, o), culled(scene.camera, twin, o);
  ASSERT_TRUE(culled.EnableBackfaceCulling()) << "the synthetic twin's structures are closed and wound outward";
  for (int frame : {0, 10, 19}) ExpectSameView(both, culled, scene.frames[static_cast<size_t>(frame)].cam_from_twin,
                                               scene.camera);
  // The twin moved onto the camera: the near plane cuts it, so the inside is seen through the cut.
  Rigid3 cut = scene.frames[0].cam_from_twin;
  cut.translation.z() = 2.0;  // the twin's origin 2 mm in front of the camera: its surface reaches behind it
  ExpectSameView(both, culled, cut, scene.camera);

  // An open structure turns culling off (its inside would show through the hole).
  PatientTwin open = twin;
  open.structures[0].mesh.faces.pop_back();
  TwinView open_view(scene.camera, open, o);
  EXPECT_FALSE(open_view.EnableBackfaceCulling());
}

}  // namespace
}  // namespace twinlabel
