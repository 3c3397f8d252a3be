// The Register tab's work without a window (session/registration_preview.h) on a synthetic STEREO project (right view
// attached as `twinlabel synth --preset stereo` does): from a working pose 5 mm / 5 deg off the ground truth, the
// stereo cloud, ICP to it and contour snap give poses that the pose preview turns into keyframes with the right
// provenance; the stereo ICP pose is within 2 mm of the truth and the global one (no pose) within 5 mm / 5 deg.
// Refusals say why.
#include "session/registration_preview.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "assets/synth_writer.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "session/pose_preview.h"
#include "session/roi_drawing.h"
#include "tests/session/session_fixtures.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

using testing::MakeStereoProject;
using testing::StereoProject;
using testing::StereoProjectOptions;

double MeanVertexErrorMm(const PatientTwin& twin, const Rigid3& a, const Rigid3& b) {
  const TriangleMesh& m = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  double sum = 0;
  for (const auto& v : m.positions) sum += ((a * v.cast<double>()) - (b * v.cast<double>())).norm();
  return sum / static_cast<double>(m.positions.size());
}

// The working pose (of a frame without keyframe) set 5 mm / 5 deg off the truth, as an expert's rough pose.
Rigid3 RoughStart(Session& s, const Rigid3& truth, const Eigen::Vector3d& axis = Eigen::Vector3d(1, 1, 0),
                  const Eigen::Vector3d& t_mm = Eigen::Vector3d(3, -4, 0)) {
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, axis.normalized())), t_mm);
  const Rigid3 start = truth * delta;
  EXPECT_TRUE(s.SetPose(start, "rough").ok());
  return start;
}

TEST(RegistrationPreview, StereoCloudThenIcpLandsWithin2mmAndIsAcceptedAsRegisteredIcp) {
  StereoProject p = MakeStereoProject("ui_reg_stereo");
  auto session = Session::Open(p.path);
  ASSERT_TRUE(session.ok()) << session.status().message();
  Session& s = **session;
  s.SetFrame(3);
  const Rigid3 truth = p.gt.frames.at(3).cam_from_twin;
  const Rigid3 start = RoughStart(s, truth);
  auto stereo = LoadSequenceStereo(s.store(), s.sequence());
  ASSERT_TRUE(stereo.ok()) << stereo.status().message();
  ASSERT_TRUE(stereo->has_value());

  // Nothing to register to before the cloud exists.
  EXPECT_NE(RegistrationRefusal(MakeRegistrationInputs(s, RegistrationKind::kCloudIcp, *stereo, nullptr))
                .find("no stereo cloud"),
            std::string::npos);

  // As the Register tab runs it: a task of the window's task manager, listed under its name.
  TaskManager tasks;
  RegistrationTask task =
      StartRegistration(tasks, MakeRegistrationInputs(s, RegistrationKind::kStereoCloud, *stereo, nullptr));
  ASSERT_EQ(tasks.List().size(), 1u);
  EXPECT_EQ(tasks.List()[0].name, "register: stereo cloud");
  ASSERT_TRUE(tasks.Wait(task.handle.id, std::chrono::minutes(2)));
  ASSERT_TRUE(task.finished());
  EXPECT_EQ(task.handle.job->state(), JobState::kDone);
  ASSERT_TRUE(task.outcome->has_value());
  RegistrationOutcome cloud = std::move(**task.outcome);
  ASSERT_TRUE(cloud.status.ok()) << cloud.status.message();
  ASSERT_TRUE(cloud.cloud);
  EXPECT_FALSE(cloud.cam_from_twin);
  EXPECT_EQ(cloud.cloud->frame, 3);
  EXPECT_GT(cloud.cloud->points.size(), 5000u);
  EXPECT_NEAR(cloud.cloud->baseline_mm, 4.5, 0.01);
  EXPECT_GT(cloud.cloud->depth_min, 100.0);
  EXPECT_FALSE(cloud.cloud->in_drawn_region);

  // A region drawn by the user replaces the twin's projected region: here a box around the left half of the twin.
  {
    const CameraModel& cam = s.camera();
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const auto& q : cloud.cloud->points) {
      const Eigen::Vector2d px = cam.Project(q);
      x0 = std::min(x0, px.x()), x1 = std::max(x1, px.x()), y0 = std::min(y0, px.y()), y1 = std::max(y1, px.y());
    }
    const double xm = 0.5 * (x0 + x1);
    RoiState roi;
    BeginRoi(roi, s.sequence().id);
    for (const Eigen::Vector2d v : {Eigen::Vector2d(x0, y0), Eigen::Vector2d(xm, y0), Eigen::Vector2d(xm, y1),
                                    Eigen::Vector2d(x0, y1)})
      AddRoiVertex(roi, v, 1.0);
    ASSERT_TRUE(CloseRoi(roi));
    RegistrationInputs in = MakeRegistrationInputs(s, RegistrationKind::kStereoCloud, *stereo, nullptr);
    in.roi = RoiMask(roi, cam.width, cam.height);
    RegistrationOutcome half = RunRegistration(in);
    ASSERT_TRUE(half.status.ok()) << half.status.message();
    ASSERT_TRUE(half.cloud);
    EXPECT_TRUE(half.cloud->in_drawn_region);
    EXPECT_EQ(half.cloud->mask_pixels, cv::countNonZero(in.roi));
    EXPECT_GT(half.cloud->points.size(), 1000u);
    EXPECT_LT(half.cloud->points.size(), cloud.cloud->points.size());
    size_t outside = 0;
    for (const auto& q : half.cloud->points)
      if (cam.Project(q).x() > xm + 2) ++outside;  // rectification resamples: a pixel or two of slack
    EXPECT_LT(outside, half.cloud->points.size() / 100) << outside << " of " << half.cloud->points.size();
  }

  RegistrationOutcome icp =
      RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kCloudIcp, *stereo, cloud.cloud));
  ASSERT_TRUE(icp.status.ok()) << icp.status.message();
  ASSERT_TRUE(icp.cam_from_twin);
  EXPECT_EQ(icp.provenance, PoseSource::kRegisteredIcp);
  const double before = MeanVertexErrorMm(p.twin, start, truth);
  const double after = MeanVertexErrorMm(p.twin, *icp.cam_from_twin, truth);
  const double t_after = TranslationDistance(*icp.cam_from_twin, truth);
  std::printf("[ gui stereo icp ] %zu points, cloud %.0f ms, ICP %.0f ms: mean vertex error %.2f -> %.2f mm, "
              "translation %.2f mm, rotation %.2f deg; %s\n",
              cloud.cloud->points.size(), cloud.ms, icp.ms, before, after, t_after,
              RotationDistance(*icp.cam_from_twin, truth) * 180 / M_PI, icp.figures.c_str());
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 2.0);
  EXPECT_LT(t_after, 2.0);

  // Through the preview, as the panel does: accepted as the frame's keyframe with its provenance, undoable.
  PosePreview preview;
  ShowPosePreviewAt(preview, icp.sequence_id, icp.frame, *icp.cam_from_twin, icp.owner, icp.provenance, icp.figures);
  ASSERT_TRUE(PosePreviewApplies(preview, s));
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  ASSERT_EQ(s.keyframes().count(3), 1u);
  EXPECT_EQ(s.keyframes().at(3).source, PoseSource::kRegisteredIcp);
  EXPECT_LT(TranslationDistance(s.keyframes().at(3).cam_from_twin, *icp.cam_from_twin), 1e-9);
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_EQ(s.keyframes().count(3), 0u);

  // Global registration (no pose) onto the same cloud.
  RegistrationOutcome global =
      RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kGlobal, *stereo, cloud.cloud));
  ASSERT_TRUE(global.status.ok()) << global.status.message();
  ASSERT_TRUE(global.cam_from_twin);
  const double global_error = MeanVertexErrorMm(p.twin, *global.cam_from_twin, truth);
  std::printf("[ gui global ] %.0f ms: mean vertex error %.2f mm; %s\n", global.ms, global_error,
              global.figures.c_str());
  EXPECT_EQ(global.provenance, PoseSource::kRegisteredIcp);
  EXPECT_TRUE(global.cam_from_twin->IsValid());
  EXPECT_NE(global.figures.find("RANSAC"), std::string::npos);
  // The cloud's largest surface, judged on the twin's visible side (was 68 mm off when the search ran on the whole
  // cloud, background included, with voxels sized by that cloud's extent): near the truth, and said to be trusted.
  EXPECT_LT(global_error, 5.0);
  EXPECT_LT(RotationDistance(*global.cam_from_twin, truth) * 180 / M_PI, 5.0);
  EXPECT_EQ(global.owner, "global");
  EXPECT_EQ(global.figures.find("NOT trusted"), std::string::npos) << global.figures;

  // A cloud of another frame is refused for this one.
  s.SetFrame(4);
  EXPECT_NE(RegistrationRefusal(MakeRegistrationInputs(s, RegistrationKind::kCloudIcp, *stereo, cloud.cloud))
                .find("frame 3"),
            std::string::npos);
}

TEST(RegistrationPreview, ContourSnapImprovesTheRoughPoseAndMonoSequencesRefuseStereo) {
  // Contour snap is not equally good everywhere: on the seed-4 640x512 scene's frame 3 a single snap matched the edges
  // with the rotation 16-18 deg off; the translation-first candidates keep it within 1.6-6.5 deg there
  // (tracking/contour_snap_test). This is the scene and frame its own test converges on.
  StereoProject p = MakeStereoProject("ui_reg_mono", {.frames = 40, .width = 0, .height = 0, .seed = 5, .attach = false});
  auto session = Session::Open(p.path);
  ASSERT_TRUE(session.ok()) << session.status().message();
  Session& s = **session;
  s.SetFrame(30);
  const Rigid3 truth = p.gt.frames.at(30).cam_from_twin;
  const Rigid3 start = RoughStart(s, truth, Eigen::Vector3d(0, 1, 1), Eigen::Vector3d(0, -3, 4));
  auto stereo = LoadSequenceStereo(s.store(), s.sequence());
  ASSERT_TRUE(stereo.ok());
  EXPECT_FALSE(stereo->has_value());
  const std::string why = RegistrationRefusal(MakeRegistrationInputs(s, RegistrationKind::kStereoCloud, *stereo, {}));
  EXPECT_NE(why.find("no right view"), std::string::npos) << why;
  RegistrationOutcome r = RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kStereoCloud, *stereo, {}));
  EXPECT_FALSE(r.status.ok());

  RegistrationOutcome snap =
      RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kContourSnap, *stereo, {}));
  ASSERT_TRUE(snap.status.ok()) << snap.status.message();
  ASSERT_TRUE(snap.cam_from_twin);
  EXPECT_EQ(snap.provenance, PoseSource::kManual);
  const double before = MeanVertexErrorMm(p.twin, start, truth);
  const double after = MeanVertexErrorMm(p.twin, *snap.cam_from_twin, truth);
  std::printf("[ gui contour snap ] %.0f ms: mean vertex error %.2f -> %.2f mm; %s\n", snap.ms, before, after,
              snap.figures.c_str());
  EXPECT_LT(after, 0.5 * before);
  EXPECT_NE(snap.figures.find("least constrained axis"), std::string::npos) << snap.figures;
  PosePreview preview;
  ShowPosePreviewAt(preview, snap.sequence_id, snap.frame, *snap.cam_from_twin, snap.owner, snap.provenance);
  ASSERT_TRUE(UsePosePreviewAsStart(preview, s).ok());
  EXPECT_LT(TranslationDistance(s.pose(), *snap.cam_from_twin), 1e-9);
  ASSERT_TRUE(s.Undo().ok());
  EXPECT_LT(TranslationDistance(s.pose(), start), 1e-9);
}

}  // namespace
}  // namespace twinlabel
