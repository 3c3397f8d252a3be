// The pose network over frames of a video (tracking/pose_network_batch.h): errors against labels, per-frame
// results equal to single predictions, cancel between frames, and a decode failure naming the frame.
#include "tracking/pose_network_batch.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"

namespace twinlabel {
namespace {

const std::string kModel = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.onnx";

// Frames of a synthetic scene rendered in memory; frames from `fail_from` on fail to decode.
class SynthVideo : public VideoSource {
 public:
  SynthVideo(const SynthScene& scene, int64_t fail_from = -1) : renderer_(scene), fail_from_(fail_from) {
    info_.width = scene.camera.width;
    info_.height = scene.camera.height;
    info_.fps = 30;
    info_.frame_count = static_cast<int64_t>(scene.frames.size());
  }
  const VideoInfo& info() const override { return info_; }
  StatusOr<cv::Mat> Frame(int64_t index) override {
    if (fail_from_ >= 0 && index >= fail_from_) return Status::Error("damaged packet");
    ++decoded;
    return renderer_.Render(static_cast<int>(index)).bgr;
  }
  int decoded = 0;

 private:
  SynthRenderer renderer_;
  int64_t fail_from_;
  VideoInfo info_;
};

SynthScene Scene(int frames) {
  SynthSceneOptions o;
  o.num_frames = frames;
  o.width = 192;
  o.height = 160;
  o.seed = 407;
  return MakeSynthScene(o);
}

TEST(PoseNetworkBatch, ComparePosesGivesTranslationRotationAndVertexDistance) {
  const SynthScene scene = Scene(1);
  const PatientTwin& twin = scene.kidney.twin;
  const Rigid3 label = scene.frames[0].cam_from_twin;
  Rigid3 moved = label;
  moved.translation += Eigen::Vector3d(3, 0, 4);  // 5 mm
  PoseError e = ComparePoses(twin, moved, label);
  EXPECT_NEAR(e.translation_mm, 5.0, 1e-9);
  EXPECT_NEAR(e.rotation_deg, 0.0, 1e-6);
  EXPECT_NEAR(e.vertex_mm, 5.0, 1e-9);  // a pure translation moves every vertex by it
  Rigid3 turned = label;
  turned.rotation = (Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * label.rotation).normalized();
  e = ComparePoses(twin, turned, label);
  EXPECT_NEAR(e.rotation_deg, 10.0, 1e-6);
  EXPECT_GT(e.vertex_mm, 0.5);
  EXPECT_NEAR(ComparePoses(twin, label, label).vertex_mm, 0.0, 1e-12);
}

TEST(PoseNetworkBatch, FramesEqualSinglePredictionsAndCompareWithLabels) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  const SynthScene scene = Scene(12);
  SynthVideo video(scene);
  std::map<int64_t, PoseLabel> labels;
  for (int64_t f : {0, 8}) labels[f] = {scene.frames[static_cast<size_t>(f)].cam_from_twin, "manual"};
  const std::vector<int64_t> frames = {0, 4, 8};
  Job job("batch");
  int seen = 0;
  auto r = RunPoseNetworkBatch(*net, video, scene.camera, scene.kidney.twin, frames, labels, &job,
                               [&](const LearnedFrameResult&) { ++seen; });
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->frames.size(), 3u);
  EXPECT_FALSE(r->cancelled);
  EXPECT_EQ(seen, 3);
  EXPECT_EQ(job.done(), 3);
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
  auto standardiser = net->MakeStandardiser(scene.camera);
  ASSERT_TRUE(standardiser.ok());
  SynthRenderer renderer(scene);
  for (size_t i = 0; i < frames.size(); ++i) {
    const LearnedFrameResult& f = r->frames[i];
    EXPECT_EQ(f.frame, frames[i]);
    auto single = net->PredictFrame(*standardiser, renderer.Render(static_cast<int>(frames[i])).bgr,
                                    scene.kidney.twin.prototype_from_twin);
    ASSERT_TRUE(single.ok());
    EXPECT_TRUE(f.cam_from_twin.IsApprox(single->cam_from_twin, 1e-12, 1e-9)) << f.frame;
    EXPECT_GT(f.ms, 0.0);
    EXPECT_EQ(f.error.has_value(), labels.count(f.frame) == 1) << f.frame;
    if (f.error) {
      EXPECT_EQ(f.label_source, "manual");
      EXPECT_NEAR(f.error->vertex_mm,
                  MeanVertexDistanceMm(scene.kidney.twin, f.cam_from_twin, labels.at(f.frame).cam_from_twin), 1e-12);
      EXPECT_LT(f.error->vertex_mm, 25.0);
    }
  }
  int64_t labelled = 0;
  const PoseError mean = r->MeanError(&labelled);
  EXPECT_EQ(labelled, 2);
  EXPECT_NEAR(mean.vertex_mm, (r->frames[0].error->vertex_mm + r->frames[2].error->vertex_mm) / 2, 1e-12);
  EXPECT_GT(r->FramesPerSecond(), 0.0);
}

TEST(PoseNetworkBatch, StopsAtCancelAndNamesAFrameThatFails) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  const SynthScene scene = Scene(10);
  SynthVideo video(scene);
  Job job("batch");
  auto r = RunPoseNetworkBatch(*net, video, scene.camera, scene.kidney.twin, {0, 1, 2, 3, 4, 5}, {}, &job,
                               [&](const LearnedFrameResult& f) {
                                 if (f.frame == 2) job.RequestCancel();
                               });
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->cancelled);
  EXPECT_EQ(r->frames.size(), 3u);  // 0, 1, 2; then it stopped
  EXPECT_EQ(video.decoded, 3);

  SynthVideo broken(scene, /*fail_from=*/7);
  auto failed = RunPoseNetworkBatch(*net, broken, scene.camera, scene.kidney.twin, {6, 7, 8}, {});
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.status().message().find("frame 7"), std::string::npos) << failed.status().message();
}

}  // namespace
}  // namespace twinlabel
