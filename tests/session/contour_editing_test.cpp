// Observed contours in the workstation without a window: the drawing gesture (session/contour_drawing.h), the session's
// undoable contour edits, the contour error cache beside the pose (session/contour_error_view.h) and Register to
// contours as a pose preview (session/registration_preview.h), on a small synthetic project.
#include <gtest/gtest.h>

#include "labelling/synthetic_contours.h"
#include "session/contour_drawing.h"
#include "session/contour_error_view.h"
#include "session/pose_preview.h"
#include "session/registration_preview.h"
#include "tests/session/session_fixtures.h"

namespace twinlabel {
namespace {

using testing::MakeSynthProject;
using testing::OpenSynth;

ObservedContour Square(const std::string& structure, double x, double y, double size) {
  ObservedContour c;
  c.structure = structure;
  c.points_px = {{x, y}, {x + size, y}, {x + size, y + size}, {x, y + size}};
  return c;
}

TEST(ContourDrawing, ClicksAndFreehandMakeAContourThatFinishesOnlyWhenComplete) {
  ContourDrawState d;
  AddContourPoint(d, {1, 1});
  EXPECT_TRUE(d.points.empty());  // not drawing
  BeginContourDrawing(d, 3, 7);
  d.structure = "tumour";
  AddContourPoint(d, {10, 10});
  AddContourPoint(d, {10, 10});  // the same point twice is one
  AddContourPoint(d, {20, 10});
  EXPECT_EQ(d.points.size(), 2u);
  auto too_few = FinishedContour(d);
  ASSERT_FALSE(too_few.ok());
  EXPECT_NE(too_few.status().message().find("at least 3"), std::string::npos) << too_few.status().message();
  // Freehand: points closer than the spacing to the last one are skipped.
  for (double x = 20.5; x <= 30; x += 0.5) AddFreehandPoint(d, {x, 12}, 2.0);
  EXPECT_EQ(d.points.size(), 2u + 5u);  // x = 20.5, 22.5, 24.5, 26.5, 28.5
  AddContourPoint(d, {std::nan(""), 3});
  EXPECT_EQ(d.points.size(), 7u);
  RemoveLastContourPoint(d);
  EXPECT_EQ(d.points.size(), 6u);
  auto done = FinishedContour(d);
  ASSERT_TRUE(done.ok()) << done.status().message();
  EXPECT_EQ(done->frame, 7);
  EXPECT_EQ(done->sequence_id, 3);
  EXPECT_EQ(done->structure, "tumour");
  EXPECT_TRUE(DrawingOnFrame(d, 3, 7));
  EXPECT_FALSE(DrawingOnFrame(d, 3, 8));
  d.structure.clear();
  EXPECT_FALSE(FinishedContour(d).ok());
  CancelContourDrawing(d);
  EXPECT_FALSE(d.drawing);
  EXPECT_TRUE(d.points.empty());
}

TEST(ContourDrawing, PickingAndVertexEditsKeepEnoughPoints) {
  const std::vector<ObservedContour> contours = {Square("a", 0, 0, 10), Square("b", 50, 50, 10)};
  auto v = NearestContourVertex(contours, {59, 51}, 3);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->contour, 1u);
  EXPECT_EQ(v->vertex, 1);
  EXPECT_FALSE(NearestContourVertex(contours, {30, 30}, 3));
  // Near the closing edge (x = 0 between the last and the first point) of the first square.
  auto line = NearestContour(contours, {0.5, 5}, 2);
  ASSERT_TRUE(line);
  EXPECT_EQ(*line, 0u);
  // Open, the closing edge does not count: the nearest are the first and the last edge, 5 px away.
  EXPECT_NEAR(DistanceToPolyline(contours[0].points_px, false, {0.5, 5}), 5.0, 1e-9);
  EXPECT_NEAR(DistanceToPolyline(contours[0].points_px, true, {0.5, 5}), 0.5, 1e-9);
  auto moved = WithVertexMoved(contours[0], 2, {12, 13});
  ASSERT_TRUE(moved.ok());
  EXPECT_EQ(moved->points_px[2], Eigen::Vector2d(12, 13));
  EXPECT_FALSE(WithVertexMoved(contours[0], 4, {1, 1}).ok());
  auto removed = WithVertexRemoved(contours[0], 0);
  ASSERT_TRUE(removed.ok());
  EXPECT_EQ(removed->points_px.size(), 3u);
  auto refused = WithVertexRemoved(*removed, 0);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("delete the contour"), std::string::npos);
}

TEST(SessionContours, AddEditDeleteAreUndoableStepsAndUndoShowsTheirFrame) {
  auto p = MakeSynthProject("ui_contours_session", 12, 160, 128, 6, true);
  auto session = OpenSynth(p);
  ASSERT_TRUE(session);
  Session& s = *session;
  const std::string organ = s.twin()->structures.front().name;
  s.SetFrame(2);
  const uint64_t r0 = s.contours_revision();
  auto id = s.AddContour(Square(organ, 20, 20, 30));
  ASSERT_TRUE(id.ok()) << id.status().message();
  ASSERT_EQ(s.FrameContours(2).size(), 1u);
  EXPECT_GT(s.contours_revision(), r0);
  EXPECT_EQ(s.FrameContours(2)[0].id, *id);
  EXPECT_FALSE(s.AddContour(Square("no_such_structure", 1, 1, 5)).ok());
  EXPECT_EQ(s.FrameContours(2).size(), 1u);

  ObservedContour edited = *WithVertexMoved(s.FrameContours(2)[0], 0, {18, 17});
  ASSERT_TRUE(s.EditContour(edited).ok());
  EXPECT_EQ(s.FrameContours(2)[0].points_px[0], Eigen::Vector2d(18, 17));
  ASSERT_TRUE(s.DeleteContour(*id).ok());
  EXPECT_TRUE(s.FrameContours(2).empty());
  EXPECT_EQ(s.history().UndoLabels().size(), 3u);

  s.SetFrame(9);
  ASSERT_TRUE(s.Undo().ok());  // the delete: back on its frame, under its id
  EXPECT_EQ(s.frame(), 2);
  ASSERT_EQ(s.FrameContours(2).size(), 1u);
  EXPECT_EQ(s.FrameContours(2)[0].id, *id);
  ASSERT_TRUE(s.Undo().ok());  // the vertex move
  EXPECT_EQ(s.FrameContours(2)[0].points_px[0], Eigen::Vector2d(20, 20));
  ASSERT_TRUE(s.Undo().ok());  // the add
  EXPECT_TRUE(s.contours().empty());
  ASSERT_TRUE(s.Redo().ok());
  EXPECT_EQ(s.FrameContours(2).size(), 1u);
  // What the store holds is what the session shows (the CLI's `contours list` reads the same).
  auto stored = s.store().ListObservedContours(s.sequence().id);
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->size(), 1u);
  EXPECT_EQ((*stored)[0].points_px[0], Eigen::Vector2d(20, 20));
}

// A session on the synthetic project with the synth's observed contours on keyframes 0 and 6 at the true pose.
std::unique_ptr<Session> SessionWithTrueContours(testing::SynthProject& p) {
  std::map<int64_t, Rigid3> truth;
  for (int64_t f : {0, 6}) truth[f] = p.gt.frames.at(static_cast<size_t>(f)).cam_from_twin;
  auto stored = StoreSyntheticContours(*p.store, p.sequence, truth);
  EXPECT_TRUE(stored.ok()) << stored.status().message();
  EXPECT_GE(stored.ok() ? stored->stored : 0, 2);
  return OpenSynth(p);
}

TEST(ContourErrorView, NearZeroAtTheTruthComputedOncePerPoseAndAsTheMetricSaysOffIt) {
  auto p = MakeSynthProject("ui_contours_error", 12, 320, 256, 6, true);
  auto session = SessionWithTrueContours(p);
  ASSERT_TRUE(session);
  Session& s = *session;
  s.SetFrame(0);
  const std::vector<ObservedContour>& contours = s.FrameContours(0);
  ASSERT_GE(contours.size(), 2u);
  ContourErrorCache cache;
  const ContourErrorFigures& at_truth =
      cache.Get(s.camera(), *s.twin(), 1, s.sequence().id, 0, s.pose(), s.contours_revision(), contours);
  EXPECT_EQ(at_truth.measured, static_cast<int>(contours.size()));
  EXPECT_LE(at_truth.mean_px, 0.5);
  std::printf("[ contour error ] at the truth: %.3f px mean, %.3f px Hausdorff, %.1f ms for %zu contours\n",
              at_truth.mean_px, at_truth.hausdorff_px, at_truth.ms, contours.size());
  cache.Get(s.camera(), *s.twin(), 1, s.sequence().id, 0, s.pose(), s.contours_revision(), contours);
  EXPECT_EQ(cache.computations(), 1);  // the same frame and pose: not recomputed
  const Rigid3 off = s.pose() * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitY())),
                                       Eigen::Vector3d(5, 0, 0));
  const ContourErrorFigures& at_off =
      cache.Get(s.camera(), *s.twin(), 1, s.sequence().id, 0, off, s.contours_revision(), contours);
  EXPECT_EQ(cache.computations(), 2);
  ASSERT_TRUE(at_off.rows[0].measured) << at_off.rows[0].problem;
  auto direct = ContourAlignmentError(s.camera(), *s.twin(), contours[0].structure, off, contours[0].points_px,
                                      contours[0].closed);
  ASSERT_TRUE(direct.ok());
  EXPECT_DOUBLE_EQ(at_off.rows[0].error.mean_px, direct->mean_px);
  EXPECT_GT(at_off.mean_px, 1.0);
  // A contour edit (a new revision) recomputes.
  cache.Get(s.camera(), *s.twin(), 1, s.sequence().id, 0, off, s.contours_revision() + 1, contours);
  EXPECT_EQ(cache.computations(), 3);
}

TEST(RegistrationPreview, RegisterToContoursFromAnOffPoseLandsOnTheTruthAndNeedsContours) {
  auto p = MakeSynthProject("ui_contours_register", 12, 320, 256, 6, true);
  auto session = SessionWithTrueContours(p);
  ASSERT_TRUE(session);
  Session& s = *session;
  s.SetFrame(3);  // no contours there
  const std::string why = RegistrationRefusal(MakeRegistrationInputs(s, RegistrationKind::kObservedContours, {}, {}));
  EXPECT_NE(why.find("no observed contour"), std::string::npos) << why;

  s.SetFrame(6);
  const Rigid3 truth = p.gt.frames.at(6).cam_from_twin;
  const Rigid3 start =
      truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized())),
                     Eigen::Vector3d(2, -2, 0));
  ASSERT_TRUE(s.SetPose(start, "rough").ok());
  RegistrationOutcome r =
      RunRegistration(MakeRegistrationInputs(s, RegistrationKind::kObservedContours, {}, {}));
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_TRUE(r.cam_from_twin);
  std::printf("[ gui register contours ] %.0f ms: %s; %.3f mm, %.3f deg from the truth\n", r.ms, r.figures.c_str(),
              TranslationDistance(*r.cam_from_twin, truth), RotationDistance(*r.cam_from_twin, truth) * 180 / M_PI);
  EXPECT_LT(TranslationDistance(*r.cam_from_twin, truth), 0.5 * TranslationDistance(start, truth));
  EXPECT_EQ(r.provenance, PoseSource::kManual);
  EXPECT_NE(r.figures.find("contour error"), std::string::npos);
  PosePreview preview;
  ShowPosePreviewAt(preview, r.sequence_id, r.frame, *r.cam_from_twin, r.owner, r.provenance, r.figures, r.doubt);
  if (!r.doubt.empty()) ConfirmPosePreviewDoubt(preview);
  ASSERT_TRUE(AcceptPosePreviewAsKeyframe(preview, s).ok());
  EXPECT_LT(TranslationDistance(s.keyframes().at(6).cam_from_twin, *r.cam_from_twin), 1e-9);
}

TEST(RegistrationPreview, RegisterToContoursWithImageEdgesRunsTheCommandsEdgeTerm) {
  // The panel's "with image edges" runs `register contours --edge-weight W` on the frame's image: the edge figures
  // come back, and the pose lands on the truth as it does without them (here the contours are complete).
  auto p = MakeSynthProject("ui_contours_edges", 12, 320, 256, 6, true);
  auto session = SessionWithTrueContours(p);
  ASSERT_TRUE(session);
  Session& s = *session;
  s.SetFrame(6);
  const Rigid3 truth = p.gt.frames.at(6).cam_from_twin;
  const Rigid3 start =
      truth * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized())),
                     Eigen::Vector3d(2, -2, 0));
  ASSERT_TRUE(s.SetPose(start, "rough").ok());
  RegistrationInputs in = MakeRegistrationInputs(s, RegistrationKind::kObservedContours, {}, {});
  in.contour_edge_weight = 1.0;
  EXPECT_EQ(RegistrationRefusal(in), "");
  const RegistrationOutcome r = RunRegistration(in);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_TRUE(r.cam_from_twin);
  std::printf("[ gui register contours + edges ] %.0f ms: %s; %.3f mm from the truth\n", r.ms, r.figures.c_str(),
              TranslationDistance(*r.cam_from_twin, truth));
  EXPECT_NE(r.figures.find("edges (weight 1.0)"), std::string::npos) << r.figures;
  EXPECT_LT(TranslationDistance(*r.cam_from_twin, truth), 0.5 * TranslationDistance(start, truth));
  in.video.reset();
  EXPECT_NE(RegistrationRefusal(in).find("needs the sequence's video"), std::string::npos);
}

}  // namespace
}  // namespace twinlabel
