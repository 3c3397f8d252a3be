#include "labelling/review_render.h"

#include <gtest/gtest.h>

#include "assets/video_source.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

TEST(ReviewRender, BurnsTheOverlayIntoEveryFrame) {
  auto p = testing::MakeSynthProject("render", 12);
  AnomalyRecord a;
  a.type = "weak_tracking";
  a.first = 8;
  a.last = 9;
  ASSERT_TRUE(p.store->AddAnomalies(p.sequence.id, {a}).ok());
  ReviewRenderOptions o;
  o.out_path = (p.dir / "review.mp4").string();
  Job job;
  auto r = RenderReviewVideo(*p.store, p.sequence, o, job);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames, 12);
  EXPECT_EQ(r->frames_with_pose, 12);
  EXPECT_EQ(r->frames_flagged, 2);
  auto review = VideoSource::Open(o.out_path);
  ASSERT_TRUE(review.ok()) << review.status().message();
  EXPECT_EQ((*review)->info().frame_count, 12);
  auto raw = VideoSource::Open((p.dir / "scene/video.mp4").string());
  ASSERT_TRUE(raw.ok());
  // The overlay changes the picture where the twin projects (the synthetic camera has no distortion).
  auto a0 = (*review)->Frame(5), b0 = (*raw)->Frame(5);
  ASSERT_TRUE(a0.ok() && b0.ok());
  cv::Mat diff;
  cv::absdiff(*a0, *b0, diff);
  EXPECT_GT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 6.0);
  o.structures = {"no-such-structure"};
  EXPECT_FALSE(RenderReviewVideo(*p.store, p.sequence, o, job).ok());
  std::filesystem::remove_all(p.dir);
}

}  // namespace
}  // namespace twinlabel
