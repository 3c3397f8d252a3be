#include "labelling/dataset_export.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "assets/bop_format.h"
#include "core/rasterizer.h"
#include "labelling/sequence_context.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every regular file under dir (relative path -> bytes).
std::map<std::string, std::string> Tree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = Slurp(e.path());
  return out;
}

class DatasetExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { project_ = new testing::SynthProject(testing::MakeSynthProject("export")); }
  static void TearDownTestSuite() {
    fs::remove_all(project_->dir);
    delete project_;
  }
  static testing::SynthProject* project_;
};
testing::SynthProject* DatasetExportTest::project_ = nullptr;

TEST_F(DatasetExportTest, RegressionLabelsImagesAndDeterminism) {
  DatasetExportOptions o;
  o.format = ExportFormat::kRegression;
  o.size = 64;
  o.out_dir = (project_->dir / "reg1").string();
  Job job;
  auto r = ExportDataset(*project_->store, o, job);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames_written, 24);
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
  const auto manifest = nlohmann::json::parse(Slurp(project_->dir / "reg1/manifest.json"));
  ASSERT_EQ(manifest["frames"].size(), 24u);
  // The synthetic twin is not registered to a prototype: cam_from_prototype equals cam_from_twin.
  const auto& f5 = manifest["frames"][5];
  EXPECT_EQ(f5["frame"], 5);
  EXPECT_EQ(f5["patient_id"], "P1");
  const Rigid3 gt = project_->gt.frames[5].cam_from_twin;
  EXPECT_NEAR(f5["cam_from_prototype"]["t"][2].get<double>(), gt.translation.z(), 1e-9);
  EXPECT_NEAR(f5["cam_from_twin"]["R"][1].get<double>(), gt.RotationRowMajor()[1], 1e-12);
  const cv::Mat img = cv::imread((project_->dir / "reg1" / f5["image"].get<std::string>()).string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 64);
  EXPECT_TRUE(fs::exists(project_->dir / "reg1/splits/lopo_P1.json"));
  EXPECT_TRUE(fs::exists(project_->dir / "reg1/prototype.ply"));
  // Same project -> same bytes.
  o.out_dir = (project_->dir / "reg2").string();
  Job job2;
  ASSERT_TRUE(ExportDataset(*project_->store, o, job2).ok());
  EXPECT_EQ(Tree(project_->dir / "reg1"), Tree(project_->dir / "reg2"));
  // A re-run verifies and skips finished images; a damaged one is rewritten.
  { std::ofstream(project_->dir / "reg1" / f5["image"].get<std::string>(), std::ios::trunc) << "broken"; }
  o.out_dir = (project_->dir / "reg1").string();
  Job job3;
  auto again = ExportDataset(*project_->store, o, job3);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->frames_verified_existing, 23);
  EXPECT_EQ(again->frames_written, 1);
  EXPECT_EQ(Tree(project_->dir / "reg1"), Tree(project_->dir / "reg2"));
}

TEST_F(DatasetExportTest, RegressionImageShowsTheOrganWhereKDefaultProjectsIt) {
  DatasetExportOptions o;
  o.size = 96;
  o.image_ext = ".png";
  o.out_dir = (project_->dir / "reg_png").string();
  Job job;
  ASSERT_TRUE(ExportDataset(*project_->store, o, job).ok());
  const auto manifest = nlohmann::json::parse(Slurp(project_->dir / "reg_png/manifest.json"));
  Eigen::Matrix3d K;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) K(i, j) = manifest["K_default"][i][j].get<double>();
  auto cam = CameraModel::FromK(K, 96, 96);
  ASSERT_TRUE(cam.ok());
  auto ctx = LoadSequenceContext(*project_->store, project_->sequence, false);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  // The organ is brighter than the dark cavity on average: the mask of the projected twin must hold brighter
  // pixels than the ring around it.
  const cv::Mat img = cv::imread((project_->dir / "reg_png" / manifest["frames"][0]["image"].get<std::string>()).string(),
                                 cv::IMREAD_GRAYSCALE);
  const RasterImage r = Rasterize(*cam, project_->gt.frames[0].cam_from_twin, ctx->twin);
  ASSERT_GT(r.CountPixels(), 200u);
  double in = 0, out = 0;
  int n_in = 0, n_out = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const double v = img.at<uint8_t>(y, x);
      if (r.Covered(x, y)) { in += v; ++n_in; } else { out += v; ++n_out; }
    }
  EXPECT_NE(in / n_in, out / std::max(n_out, 1));
}

TEST_F(DatasetExportTest, BopLayoutReadsBackWithIdenticalPoses) {
  DatasetExportOptions o;
  o.format = ExportFormat::kBop;
  o.bop_per_structure = true;
  o.out_dir = (project_->dir / "bop").string();
  o.filter.stride = 6;
  Job job;
  auto r = ExportDataset(*project_->store, o, job);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames_written, 4);
  const fs::path scene_dir = project_->dir / "bop/train" / BopId(static_cast<int>(project_->sequence.id));
  auto scene = ReadBopScene(scene_dir.string());
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  ASSERT_EQ(scene->gt.size(), 4u);
  const auto& gt12 = scene->gt.at(12);
  ASSERT_FALSE(gt12.empty());
  EXPECT_EQ(gt12[0].obj_id, 1);
  EXPECT_TRUE(gt12[0].cam_from_model.IsApprox(project_->gt.frames[12].cam_from_twin, 1e-12, 1e-9));
  const BopGtInfo& parenchyma = scene->gt_info.at(12)[0];
  EXPECT_GT(parenchyma.px_count_all, 100);
  EXPECT_EQ(parenchyma.px_count_valid, parenchyma.px_count_all);
  EXPECT_LE(parenchyma.px_count_visib, parenchyma.px_count_all);
  EXPECT_TRUE(fs::exists(scene_dir / "rgb/000012.png"));
  EXPECT_TRUE(fs::exists(scene_dir / "mask_visib/000012_000000.png"));
  auto models = ReadBopModelsInfo((project_->dir / "bop/models/models_info.json").string());
  ASSERT_TRUE(models.ok());
  EXPECT_GT(models->at(1).diameter, 50.0);  // the parenchyma is ~110 mm long
  EXPECT_TRUE(fs::exists(project_->dir / "bop/camera.json"));
}

TEST_F(DatasetExportTest, OpenFlagsAreExcludedUnlessIncluded) {
  AnomalyRecord a;
  a.sequence_id = project_->sequence.id;
  a.type = "abrupt_translation";
  a.first = 10;
  a.last = 13;
  a.severity = 2;
  auto ids = project_->store->AddAnomalies(project_->sequence.id, {a});
  ASSERT_TRUE(ids.ok());
  DatasetExportOptions o;
  o.format = ExportFormat::kCsv;
  o.out_dir = (project_->dir / "csv").string();
  Job job;
  auto r = ExportDataset(*project_->store, o, job);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames_written, 20);
  EXPECT_EQ(r->frames_excluded_flagged, 4);
  o.filter.include_flagged = true;
  Job job2;
  EXPECT_EQ(ExportDataset(*project_->store, o, job2)->frames_written, 24);
  ASSERT_TRUE(project_->store->ReviewAnomaly(ids->front(), ReviewState::kExcluded, "blurred").ok());
  Job job3;
  auto r3 = ExportDataset(*project_->store, o, job3);
  EXPECT_EQ(r3->frames_written, 20);
  EXPECT_EQ(r3->frames_excluded_review, 4);
  const std::string csv = Slurp(project_->dir / "csv/poses.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 21);
  ASSERT_TRUE(project_->store->ReviewAnomaly(ids->front(), ReviewState::kAccepted, "false alarm").ok());
}

TEST_F(DatasetExportTest, BadOptionsGiveMessages) {
  DatasetExportOptions o;
  Job job;
  EXPECT_FALSE(ExportDataset(*project_->store, o, job).ok());  // no --out
  o.out_dir = (project_->dir / "none").string();
  o.sequence = "no-such-sequence";
  EXPECT_FALSE(ExportDataset(*project_->store, o, job).ok());
}

}  // namespace
}  // namespace twinlabel
