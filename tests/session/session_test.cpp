#include "session/session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "assets/twin_io.h"
#include "core/mesh_primitives.h"
#include "tests/temp_cleanup.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// A project whose sequence has intrinsics and a twin but whose video file is missing.
std::string MakeProject(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_ui_session_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  testing::RemoveAtExit(dir);
  fs::create_directories(dir);
  PatientTwin twin;
  twin.name = "ball";
  TwinStructure s;
  s.name = "parenchyma";
  s.role = StructureRole::kParenchyma;
  s.mesh = MakeUvSphere(30, 24, 12);
  twin.structures.push_back(s);
  auto twin_json = SaveTwin((dir / "twin").string(), twin);
  EXPECT_TRUE(twin_json.ok()) << twin_json.status().message();
  const std::string project = (dir / "p.twinlabel").string();
  auto store = ProjectStore::Create(project);
  EXPECT_TRUE(store.ok()) << store.status().message();
  TwinRecord tr;
  tr.name = "ball";
  tr.description_path = *twin_json;
  tr.structures.push_back({"parenchyma", StructureRole::kParenchyma, "parenchyma.ply", {0.8f, 0.3f, 0.3f}, 1.0f, true});
  auto twin_id = (*store)->AddTwin(tr);
  EXPECT_TRUE(twin_id.ok()) << twin_id.status().message();
  SequenceRecord seq;
  seq.name = "seq";
  seq.video_path = (dir / "missing.mp4").string();
  seq.twin_id = *twin_id;
  seq.fps = 30;
  seq.frame_count = 100;
  seq.width = 640;
  seq.height = 480;
  seq.fx = seq.fy = 500;
  seq.cx = 319.5;
  seq.cy = 239.5;
  auto seq_id = (*store)->AddSequence(seq);
  EXPECT_TRUE(seq_id.ok()) << seq_id.status().message();
  return project;
}

TEST(Session, MissingVideoKeepsTheSessionAndReportsIt) {
  const std::string project = MakeProject("missing");
  auto session = Session::Open(project);
  ASSERT_TRUE(session.ok()) << session.status().message();
  Session& s = **session;
  ASSERT_NE(s.twin(), nullptr);
  EXPECT_EQ(s.video(), nullptr);
  bool video_problem = false;
  for (const LoadProblem& p : s.problems()) video_problem |= p.kind == LoadProblem::Kind::kVideo;
  EXPECT_TRUE(video_problem);
  EXPECT_EQ(s.frame_count(), 100);
  EXPECT_TRUE(s.has_pose());  // a fitted default pose
  EXPECT_GT((s.pose() * s.twin()->Centroid()).z(), 30.0);
  EXPECT_FALSE(Session::Open(project + ".nope").ok());
}

TEST(Session, DragKeyframeUndoRedoGoThroughTheStore) {
  const std::string project = MakeProject("undo");
  {
    auto opened = Session::Open(project);
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    Session& s = **opened;
    s.SetFrame(12);
    const Rigid3 start = s.pose();
    // A drag of many updates is one draft step.
    s.BeginPoseEdit();
    Rigid3 p = start;
    for (int i = 0; i < 20; ++i) {
      p = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitY())) * start.rotation,
                 start.translation + Eigen::Vector3d(0.5 * i, 0, 0));
      s.UpdatePoseEdit(p);
    }
    ASSERT_TRUE(s.EndPoseEdit("rotate twin").ok());
    EXPECT_EQ(s.history().NumUndoSteps(), 1u);
    EXPECT_EQ(s.pose_origin(), PoseOrigin::kDraft);
    ASSERT_TRUE(s.ToggleKeyframe("first", SurgicalPhase::kKidneyExposure).ok());
    EXPECT_EQ(s.history().NumUndoSteps(), 2u);
    auto stored = s.store().GetKeyframe(s.sequence().id, 12);
    ASSERT_TRUE(stored.ok() && stored->has_value());
    EXPECT_TRUE((*stored)->cam_from_twin.IsApprox(p, 1e-9, 1e-6));
    EXPECT_EQ((*stored)->note, "first");
    EXPECT_EQ((*stored)->phase, SurgicalPhase::kKidneyExposure);
    // Undo removes the keyframe (the draft comes back), redo restores it.
    s.SetFrame(40);
    ASSERT_TRUE(s.Undo().ok());
    EXPECT_EQ(s.frame(), 12);
    EXPECT_FALSE(s.store().GetKeyframe(s.sequence().id, 12)->has_value());
    EXPECT_EQ(s.pose_origin(), PoseOrigin::kDraft);
    ASSERT_TRUE(s.Redo().ok());
    EXPECT_TRUE(s.store().GetKeyframe(s.sequence().id, 12)->has_value());
    EXPECT_EQ(s.pose_origin(), PoseOrigin::kKeyframe);
    // Editing a keyframe's pose writes it; one undo restores the previous pose.
    const Rigid3 moved(p.rotation, p.translation + Eigen::Vector3d(0, 3, 0));
    ASSERT_TRUE(s.SetPose(moved, "move twin").ok());
    EXPECT_TRUE((*s.store().GetKeyframe(s.sequence().id, 12))->cam_from_twin.IsApprox(moved, 1e-9, 1e-6));
    ASSERT_TRUE(s.Undo().ok());
    EXPECT_TRUE((*s.store().GetKeyframe(s.sequence().id, 12))->cam_from_twin.IsApprox(p, 1e-9, 1e-6));
    EXPECT_TRUE(s.pose().IsApprox(p, 1e-9, 1e-6));
    ASSERT_TRUE(s.SaveUiState("frame", "12").ok());
  }
  // Reopening restores the frame and finds the keyframe.
  auto again = Session::Open(project);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*again)->frame(), 12);
  EXPECT_EQ((*again)->keyframes().size(), 1u);
  EXPECT_EQ((*again)->pose_origin(), PoseOrigin::kKeyframe);
}

TEST(Session, NeighbouringKeyframes) {
  const std::string project = MakeProject("neighbours");
  auto opened = Session::Open(project);
  ASSERT_TRUE(opened.ok());
  Session& s = **opened;
  for (int f : {10, 50, 90}) {
    s.SetFrame(f);
    ASSERT_TRUE(s.ToggleKeyframe().ok());
  }
  EXPECT_EQ(s.PrevKeyframe(50).value(), 10);
  EXPECT_EQ(s.NextKeyframe(50).value(), 90);
  EXPECT_FALSE(s.PrevKeyframe(10).has_value());
  s.SetFrame(1000);
  EXPECT_EQ(s.frame(), 99);  // clamped
  EXPECT_EQ(s.pose_origin(), PoseOrigin::kNone);
}

}  // namespace
}  // namespace twinlabel

namespace twinlabel {
namespace {

TEST(Session, CheckRaisesFlagsAndReviewsAreUndoable) {
  const std::string project = MakeProject("review");
  auto opened = Session::Open(project);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  Session& s = **opened;
  // Tracked poses 10..60 with a 40 mm teleport at frame 35.
  std::vector<FramePose> poses;
  for (int64_t f = 10; f <= 60; ++f) {
    FramePose p;
    p.frame = f;
    p.source = PoseSource::kFused;
    p.cam_from_twin = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * f + (f >= 35 ? 40.0 : 0.0), 0, 200));
    p.quality.inliers = 80;
    p.quality.reprojection_px = 0.5;
    p.quality.visible_fraction = 0.8;
    p.quality.confidence = 0.9;
    poses.push_back(p);
  }
  ASSERT_TRUE(s.store().WriteFramePoses(s.sequence().id, poses).ok());
  ASSERT_TRUE(s.Reload().ok());
  EXPECT_TRUE(s.anomalies().empty());
  ASSERT_TRUE(s.RunCheck().ok());
  const AnomalyRecord* jump = nullptr;
  for (const AnomalyRecord& a : s.anomalies())
    if (a.type == "abrupt_translation") jump = &a;
  ASSERT_NE(jump, nullptr);
  EXPECT_EQ(jump->first, 35);
  const int64_t id = jump->id;
  ASSERT_TRUE(s.ReviewFlag(id, ReviewState::kExcluded, "tool in front").ok());
  auto state_of = [&](int64_t flag) {
    for (const AnomalyRecord& a : s.anomalies())
      if (a.id == flag) return a.review;
    return ReviewState::kOpen;
  };
  EXPECT_EQ(state_of(id), ReviewState::kExcluded);
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_EQ(state_of(id), ReviewState::kOpen);
  ASSERT_TRUE(s.Redo().ok());
  EXPECT_EQ(state_of(id), ReviewState::kExcluded);
  // A second check keeps the reviewed flag.
  ASSERT_TRUE(s.RunCheck().ok());
  bool kept = false;
  for (const AnomalyRecord& a : s.anomalies()) kept |= a.type == "abrupt_translation" && a.review == ReviewState::kExcluded;
  EXPECT_TRUE(kept);
}

}  // namespace
}  // namespace twinlabel
