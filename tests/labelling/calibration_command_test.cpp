// Replacing a sequence's intrinsics as an undoable edit (issue 20): the estimated mark goes and comes back with
// the camera, in one step, and the keyframes' overlay motion is measured with the same pose.
#include <gtest/gtest.h>

#include "core/mesh_primitives.h"
#include "labelling/calibration_command.h"
#include "labelling/project_setup.h"
#include "labelling/project_store.h"
#include "labelling/sequence_context.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::TempDir;

TEST(CalibrationCommandTest, EstimatedCameraFromFieldOfView) {
  StatusOr<CameraModel> cam = EstimatedCamera(1280, 720, 70.0);
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  EXPECT_NEAR(cam->fx, 640.0 / std::tan(35.0 * M_PI / 180.0), 1e-9);  // 914.0 px
  EXPECT_DOUBLE_EQ(cam->fx, cam->fy);
  EXPECT_DOUBLE_EQ(cam->cx, 639.5);
  EXPECT_DOUBLE_EQ(cam->cy, 359.5);
  EXPECT_FALSE(cam->HasDistortion());
  EXPECT_FALSE(EstimatedCamera(1280, 720, 0.0).ok());
  EXPECT_FALSE(EstimatedCamera(1280, 720, 180.0).ok());
}

TEST(CalibrationCommandTest, ReplacesKClearsTheMarkAndUndoRestoresBoth) {
  TempDir dir;
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok()) << store.status().message();
  const CameraModel guess = *EstimatedCamera(64, 48, 70.0);
  SequenceRecord seq;
  seq.video_path = dir.File("video.mp4");
  seq.width = 64;
  seq.height = 48;
  seq.frame_count = 10;
  seq.fx = guess.fx;
  seq.fy = guess.fy;
  seq.cx = guess.cx;
  seq.cy = guess.cy;
  const int64_t id = *(*store)->AddSequence(seq);
  ASSERT_TRUE((*store)->SetSetting(CalibrationSettingKey(id), "estimated:fov=70").ok());
  const CameraModel real =
      *CameraModel::FromK((Eigen::Matrix3d() << 60, 0, 31, 0, 61, 24, 0, 0, 1).finished(), 64, 48, {-0.05, 0.01, 0, 0, 0});

  UndoStack history(**store);
  ASSERT_TRUE(history.Apply(std::make_unique<CalibrationCommand>(id, dir.File("calib.yaml"), real)).ok());
  EXPECT_EQ(history.NumUndoSteps(), 1u);
  EXPECT_EQ(history.UndoLabel(), "Set calibration");
  SequenceRecord after = *(*store)->GetSequence(id);
  EXPECT_DOUBLE_EQ(after.fx, 60.0);
  EXPECT_DOUBLE_EQ(after.fy, 61.0);
  EXPECT_EQ(after.calibration_path, "calib.yaml");
  ASSERT_EQ(after.dist.size(), real.Distortion().size());
  EXPECT_DOUBLE_EQ(after.dist[0], -0.05);
  EXPECT_EQ(*SequenceCalibrationMark(**store, id), "");

  ASSERT_TRUE(history.Undo().ok());
  SequenceRecord undone = *(*store)->GetSequence(id);
  EXPECT_DOUBLE_EQ(undone.fx, guess.fx);
  EXPECT_DOUBLE_EQ(undone.cx, guess.cx);
  EXPECT_EQ(undone.calibration_path, "");
  EXPECT_TRUE(undone.dist.empty() || std::all_of(undone.dist.begin(), undone.dist.end(), [](double d) { return d == 0; }));
  EXPECT_EQ(*SequenceCalibrationMark(**store, id), "estimated:fov=70");

  ASSERT_TRUE(history.Redo().ok());
  EXPECT_DOUBLE_EQ((*store)->GetSequence(id)->fx, 60.0);
  EXPECT_EQ(*SequenceCalibrationMark(**store, id), "");

  // Audited: the camera change with both states.
  auto audit = (*store)->ReadAudit();
  ASSERT_TRUE(audit.ok());
  int changes = 0;
  for (const AuditEntry& e : *audit) changes += e.action.find("set_sequence_calibration") != std::string::npos ? 1 : 0;
  EXPECT_EQ(changes, 3);  // apply, undo, redo

  // A camera of another size is refused and changes nothing.
  const CameraModel wrong = *CameraModel::FromK(real.K(), 50, 50);
  EXPECT_FALSE(history.Apply(std::make_unique<CalibrationCommand>(id, dir.File("other.yaml"), wrong)).ok());
  EXPECT_DOUBLE_EQ((*store)->GetSequence(id)->fx, 60.0);
  EXPECT_EQ(history.NumUndoSteps(), 1u);
}

TEST(CalibrationCommandTest, OverlayMotionOfTheSamePose) {
  PatientTwin twin;
  TwinStructure s;
  s.name = "parenchyma";
  s.role = StructureRole::kParenchyma;
  s.mesh = MakeBox(Eigen::Vector3d(40, 60, 30));
  twin.structures.push_back(s);
  KeyframeRecord kf;
  kf.frame = 7;
  kf.cam_from_twin.translation = Eigen::Vector3d(0, 0, 200);
  const CameraModel a = *EstimatedCamera(64, 48, 70.0);
  std::vector<OverlayMotion> same = MeasureOverlayMotion(twin, {kf}, a, a);
  ASSERT_EQ(same.size(), 1u);
  EXPECT_EQ(same[0].frame, 7);
  EXPECT_GT(same[0].points, 0);
  EXPECT_DOUBLE_EQ(same[0].max_px, 0.0);
  // Focal length x1.25 about the principal point: a point at radius r px moves by 0.25 r.
  CameraModel b = a;
  b.fx *= 1.25;
  b.fy *= 1.25;
  std::vector<OverlayMotion> moved = MeasureOverlayMotion(twin, {kf}, a, b);
  ASSERT_EQ(moved.size(), 1u);
  double max_r = 0.0;
  for (const auto& p : s.mesh.positions) {
    const Eigen::Vector2d px = a.Project(kf.cam_from_twin * p.cast<double>());
    max_r = std::max(max_r, (px - Eigen::Vector2d(a.cx, a.cy)).norm());
  }
  EXPECT_NEAR(moved[0].max_px, 0.25 * max_r, 1e-6);
  EXPECT_GT(moved[0].mean_px, 0.0);
  EXPECT_LE(moved[0].mean_px, moved[0].max_px);
}

}  // namespace
}  // namespace twinlabel
