// `twinlabel evaluate` on a synthetic project with observed contours from the exact ground truth: near-zero contour
// error at the true poses, and at poses 5 mm / 5 deg off the figures a direct computation gives.
#include "labelling/evaluation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <set>

#include "labelling/sequence_context.h"
#include "labelling/synthetic_contours.h"
#include "tests/labelling/export_fixture.h"
#include "tracking/pose_network_batch.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// The pose turned by 5 deg about an axis through the twin's centroid and moved by 5 mm (camera frame).
Rigid3 FiveOff(const Rigid3& pose, const Eigen::Vector3d& centroid_in_twin, int k) {
  const Eigen::Vector3d c = pose * centroid_in_twin;
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.5 * k, -0.3).normalized();
  const Eigen::Vector3d shift = 5.0 * Eigen::Vector3d(0.6, (k % 2 ? 0.8 : -0.8), 0.0);
  const Rigid3 turn(Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * M_PI / 180.0, axis)), Eigen::Vector3d::Zero());
  return Rigid3(Eigen::Quaterniond::Identity(), c + shift) * turn * Rigid3(Eigen::Quaterniond::Identity(), -c) * pose;
}

class EvaluationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    project_ = new testing::SynthProject(testing::MakeSynthProject("evaluate", 24, 192, 160, 6, true));
    std::map<int64_t, Rigid3> truth;
    for (const PoseTrackFrame& f : project_->gt.frames)
      if (f.index % 6 == 0) truth[f.index] = f.cam_from_twin;
    auto stored = StoreSyntheticContours(*project_->store, project_->sequence, truth);
    ASSERT_TRUE(stored.ok()) << stored.status().message();
    stored_ = stored->stored;
  }
  static void TearDownTestSuite() {
    fs::remove_all(project_->dir);
    delete project_;
  }
  static testing::SynthProject* project_;
  static int64_t stored_;
};
testing::SynthProject* EvaluationTest::project_ = nullptr;
int64_t EvaluationTest::stored_ = 0;

TEST_F(EvaluationTest, AtTheTruePosesTheContourErrorIsBelowHalfAPixel) {
  ASSERT_GE(stored_, 4);  // at least the organ on each of the 4 keyframes
  EvaluationOptions o;
  o.source = "keyframes";
  auto result = EvaluateProject(*project_->store, o);
  ASSERT_TRUE(result.ok()) << result.status().message();
  ASSERT_EQ(result->size(), 1u);
  const SequenceEvaluation& e = (*result)[0];
  EXPECT_EQ(e.frames, 4);
  EXPECT_EQ(e.labelled_frames, 4);
  EXPECT_NEAR(e.translation_mm.max, 0.0, 1e-9);
  EXPECT_EQ(static_cast<int64_t>(e.contours.size()), stored_);
  ASSERT_TRUE(e.by_structure.count("parenchyma"));
  ASSERT_TRUE(e.by_structure.count("tumour_exophytic"));
  for (const ContourEvaluation& c : e.contours) {
    ASSERT_TRUE(c.ok) << c.problem;
    EXPECT_LE(c.error.mean_px, 0.5) << c.structure << " frame " << c.frame;
    EXPECT_LE(c.error.hausdorff_px, 1.5) << c.structure << " frame " << c.frame;
  }
  const std::string report = EvaluationReport(*result, o.source);
  std::printf("%s", report.c_str());
  EXPECT_NE(report.find("tumour_exophytic"), std::string::npos) << report;
  const nlohmann::json j = EvaluationToJson(*result, o.source);
  EXPECT_EQ(j["sequences"][0]["contours"].size(), static_cast<size_t>(stored_));
}

TEST_F(EvaluationTest, AtPosesFiveMmAndFiveDegreesOffItReportsTheDirectFigures) {
  auto ctx = LoadSequenceContext(*project_->store, project_->sequence, false);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  const Eigen::Vector3d centroid = ctx->twin.Centroid();
  std::vector<FramePose> off;
  int k = 0;
  for (const PoseTrackFrame& f : project_->gt.frames) {
    if (f.index % 6 != 0) continue;
    FramePose p;
    p.frame = f.index;
    p.cam_from_twin = FiveOff(f.cam_from_twin, centroid, k++);
    p.source = PoseSource::kRegisteredIcp;
    off.push_back(p);
  }
  ASSERT_TRUE(project_->store->WriteFramePoses(project_->sequence.id, off).ok());
  EvaluationOptions o;
  o.source = "registered_icp";
  auto result = EvaluateProject(*project_->store, o);
  ASSERT_TRUE(result.ok()) << result.status().message();
  const SequenceEvaluation& e = (*result)[0];
  EXPECT_EQ(e.labelled_frames, 4);
  EXPECT_NEAR(e.translation_mm.mean, 5.0, 1e-6);
  EXPECT_NEAR(e.translation_mm.sd, 0.0, 1e-6);
  EXPECT_NEAR(e.rotation_deg.mean, 5.0, 1e-6);
  double vertex = 0;
  for (const FramePose& p : off)
    vertex += MeanVertexDistanceMm(ctx->twin, p.cam_from_twin,
                                   (*project_->store->GetKeyframe(project_->sequence.id, p.frame))->cam_from_twin, 1);
  EXPECT_NEAR(e.vertex_mm.mean, vertex / 4.0, 1e-9);

  // Each contour's figure is the one computed directly for that contour at that pose.
  auto contours = project_->store->ListObservedContours(project_->sequence.id);
  ASSERT_TRUE(contours.ok());
  ASSERT_EQ(e.contours.size(), contours->size());
  std::map<std::string, double> sum;
  for (size_t i = 0; i < contours->size(); ++i) {
    const ObservedContour& c = (*contours)[i];
    const Rigid3& pose = off[static_cast<size_t>(c.frame / 6)].cam_from_twin;
    auto direct = ContourAlignmentError(ctx->camera, ctx->twin, c.structure, pose, c.points_px, c.closed);
    ASSERT_TRUE(direct.ok()) << direct.status().message();
    ASSERT_TRUE(e.contours[i].ok) << e.contours[i].problem;
    EXPECT_DOUBLE_EQ(e.contours[i].error.mean_px, direct->mean_px);
    EXPECT_DOUBLE_EQ(e.contours[i].error.hausdorff_mm, direct->hausdorff_mm);
    EXPECT_GT(direct->mean_px, 1.0);  // far from the true outline
    sum[c.structure] += direct->mean_mm;
  }
  std::printf("%s", EvaluationReport(*result, o.source).c_str());
  for (const auto& entry : e.by_structure)
    EXPECT_NEAR(entry.second.mean_mm.mean, sum[entry.first] / static_cast<double>(entry.second.mean_mm.n), 1e-9);
  ASSERT_TRUE(project_->store->DeleteFramePoses(project_->sequence.id, 0, 23).ok());
}

TEST_F(EvaluationTest, NoisyContoursCostAboutTheNoise) {
  std::map<int64_t, Rigid3> truth = {{0, project_->gt.frames[0].cam_from_twin}};
  SyntheticContourOptions noisy;
  noisy.noise_px = 1.0;
  noisy.seed = 4;
  noisy.structures = {"parenchyma"};
  auto before = project_->store->ListObservedContours(project_->sequence.id);
  ASSERT_TRUE(before.ok());
  auto stored = StoreSyntheticContours(*project_->store, project_->sequence, truth, noisy);
  ASSERT_TRUE(stored.ok()) << stored.status().message();
  auto after = project_->store->ListObservedContours(project_->sequence.id);
  ASSERT_TRUE(after.ok());
  ASSERT_EQ(stored->stored, 1);
  ASSERT_EQ(after->size(), before->size() + 1);
  std::set<int64_t> old_ids;
  for (const ObservedContour& c : *before) old_ids.insert(c.id);
  const ObservedContour* added = nullptr;
  for (const ObservedContour& c : *after)
    if (!old_ids.count(c.id)) added = &c;
  ASSERT_NE(added, nullptr);
  EXPECT_EQ(added->frame, 0);
  auto ctx = LoadSequenceContext(*project_->store, project_->sequence, false);
  ASSERT_TRUE(ctx.ok());
  auto e = ContourAlignmentError(ctx->camera, ctx->twin, "parenchyma", truth[0], added->points_px, true);
  ASSERT_TRUE(e.ok()) << e.status().message();
  // Independent N(0, 1) noise per point: about 0.8 px at the clicked points, less along the segments between.
  EXPECT_GT(e->mean_px, 0.2);
  EXPECT_LT(e->mean_px, 1.0);
  ASSERT_TRUE(project_->store->DeleteObservedContour(added->id).ok());

  SyntheticContourOptions unknown;
  unknown.structures = {"spleen"};
  auto refused = StoreSyntheticContours(*project_->store, project_->sequence, truth, unknown);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("unknown structure 'spleen'"), std::string::npos);
  EvaluationOptions bad;
  bad.source = "guesswork";
  EXPECT_FALSE(EvaluateProject(*project_->store, bad).ok());
}

TEST_F(EvaluationTest, PartlyHiddenContoursAreOpenArcsOnTheTrueOutline) {
  std::map<int64_t, Rigid3> truth = {{0, project_->gt.frames[0].cam_from_twin}};
  SyntheticContourOptions whole, hidden;
  whole.structures = hidden.structures = {"parenchyma"};
  hidden.hidden_fraction = 0.4;
  hidden.seed = 9;
  auto before = project_->store->ListObservedContours(project_->sequence.id);
  ASSERT_TRUE(before.ok());
  std::set<int64_t> old_ids;
  for (const ObservedContour& c : *before) old_ids.insert(c.id);
  ASSERT_TRUE(StoreSyntheticContours(*project_->store, project_->sequence, truth, whole).ok());
  ASSERT_TRUE(StoreSyntheticContours(*project_->store, project_->sequence, truth, hidden).ok());
  auto after = project_->store->ListObservedContours(project_->sequence.id);
  ASSERT_TRUE(after.ok());
  std::vector<ObservedContour> added;
  for (const ObservedContour& c : *after)
    if (!old_ids.count(c.id)) added.push_back(c);
  ASSERT_EQ(added.size(), 2u);
  const ObservedContour& full = added[0].closed ? added[0] : added[1];
  const ObservedContour& arc = added[0].closed ? added[1] : added[0];
  EXPECT_TRUE(full.closed);
  EXPECT_FALSE(arc.closed);
  EXPECT_NEAR(static_cast<double>(arc.points_px.size()), 0.6 * full.points_px.size(), 2.0);
  // The visible arc lies on the true outline: at the truth its (one-sided) error is that of the whole contour.
  auto ctx = LoadSequenceContext(*project_->store, project_->sequence, false);
  ASSERT_TRUE(ctx.ok());
  auto e = ContourAlignmentError(ctx->camera, ctx->twin, "parenchyma", truth[0], arc.points_px, false);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_LT(e->mean_px, 0.5);
  for (const ObservedContour& c : added) ASSERT_TRUE(project_->store->DeleteObservedContour(c.id).ok());
  SyntheticContourOptions too_much;
  too_much.hidden_fraction = 0.95;
  EXPECT_FALSE(StoreSyntheticContours(*project_->store, project_->sequence, truth, too_much).ok());
}

}  // namespace
}  // namespace twinlabel
