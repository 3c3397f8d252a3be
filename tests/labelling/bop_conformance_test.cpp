// BOP conformance of the export (issue 19, item 7): px_count_all of a cut-off organ, re-centred models, several
// twins, sequence names that map to one folder, and a resumed export whose camera or K_default changed.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <nlohmann/json.hpp>

#include "assets/bop_format.h"
#include "assets/mesh_io.h"
#include "assets/twin_io.h"
#include "labelling/bop_gt_info.h"
#include "labelling/dataset_export.h"
#include "labelling/export_util.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Adds a second sequence to `p` (its own copy of the synthetic video) whose twin is the first one scaled by `scale`,
// with the same ground-truth keyframes and fused poses.
SequenceRecord AddSecondSequence(testing::SynthProject& p, const std::string& name, float scale) {
  SynthSceneOptions so;
  so.num_frames = static_cast<int>(p.gt.frames.size());
  so.width = p.sequence.width;
  so.height = p.sequence.height;
  so.seed = 3;
  auto written = WriteSynthScene((p.dir / ("scene_" + name)).string(), MakeSynthScene(so));
  if (!written.ok()) throw std::runtime_error(written.status().message());
  auto twin = LoadTwin(written->twin_path);
  if (!twin.ok()) throw std::runtime_error(twin.status().message());
  for (TwinStructure& s : twin->structures)
    for (auto& v : s.mesh.positions) v *= scale;
  auto twin_path = SaveTwin((p.dir / ("twin_" + name)).string(), *twin);
  if (!twin_path.ok()) throw std::runtime_error(twin_path.status().message());
  AddSequenceOptions add;
  add.video_path = written->video_path;
  add.calibration_path = written->calibration_path;
  add.twin_path = *twin_path;
  add.name = name;
  add.patient_id = "P2";
  auto seq = AddSequenceFromFiles(*p.store, add);
  if (!seq.ok()) throw std::runtime_error(seq.status().message());
  KeyframeImportOptions kio;
  kio.frames = {0, 12};
  if (auto imported = ImportKeyframesFromTrack(*p.store, seq->sequence, p.gt, kio, "gt"); !imported.ok())
    throw std::runtime_error(imported.status().message());
  std::vector<FramePose> poses;
  for (const PoseTrackFrame& f : p.gt.frames) {
    FramePose fp;
    fp.frame = f.index;
    fp.cam_from_twin = f.cam_from_twin;
    fp.source = PoseSource::kFused;
    fp.quality.inliers = 100;
    poses.push_back(fp);
  }
  if (Status s = p.store->WriteFramePoses(seq->sequence.id, poses); !s.ok()) throw std::runtime_error(s.message());
  return seq->sequence;
}

StatusOr<DatasetExportResult> Export(const testing::SynthProject& p, ExportFormat format, const fs::path& out,
                                     bool per_structure = false, bool recentre = false) {
  DatasetExportOptions o;
  o.format = format;
  o.out_dir = out.string();
  o.bop_per_structure = per_structure;
  o.bop_recentre = recentre;
  o.size = 32;
  o.filter.stride = 12;
  Job job;
  return ExportDataset(*p.store, o, job);
}

// A flat square plate (both windings) of half-size h mm at depth z mm, centred at (x, 0, z).
PatientTwin Plate(double x, double z, double h) {
  PatientTwin twin;
  TriangleMesh m;
  for (int i = 0; i < 4; ++i)
    m.positions.emplace_back(static_cast<float>(x + (i & 1 ? h : -h)), static_cast<float>(i & 2 ? h : -h),
                             static_cast<float>(z));
  m.faces = {{0, 1, 2}, {1, 3, 2}, {0, 2, 1}, {1, 2, 3}};
  twin.structures.push_back({"plate", StructureRole::kParenchyma, "", std::move(m), {}, 1.f, true});
  return twin;
}

TEST(BopConformance, CutOffSilhouetteCountsItsPartOutsideTheImage) {
  auto cam = CameraModel::FromK((Eigen::Matrix3d() << 300, 0, 159.5, 0, 300, 119.5, 0, 0, 1).finished(), 320, 240);
  ASSERT_TRUE(cam.ok());
  // 40 mm plate at 150 mm: an 80 x 80 px square (6400 px), centred on the left border (u = -0.5): half outside.
  const double z = 150.0, x = (-0.5 - 159.5) * z / 300.0;
  const PatientTwin twin = Plate(x, z, 20.0);
  const RasterImage full = Rasterize(*cam, Rigid3::Identity(), twin);
  const BopObjectMasks m = ComputeBopObject(*cam, Rigid3::Identity(), twin, {0}, full);
  EXPECT_NEAR(m.info.px_count_all, 6400, 200);
  EXPECT_NEAR(m.info.px_count_visib, 3200, 120);
  EXPECT_EQ(m.info.px_count_valid, static_cast<int>(std::count(m.mask.begin(), m.mask.end(), 255)));
  EXPECT_EQ(m.info.px_count_visib, static_cast<int>(std::count(m.mask_visib.begin(), m.mask_visib.end(), 255)));
  EXPECT_NEAR(m.info.visib_fract, 0.5, 0.03);
  EXPECT_DOUBLE_EQ(m.info.visib_fract, static_cast<double>(m.info.px_count_visib) / m.info.px_count_all);
  EXPECT_LT(m.info.bbox_obj[0], -30);                      // the whole box starts ~40 px left of the image
  EXPECT_EQ(m.info.bbox_visib[0], 0);                      // the visible box starts at the border
  EXPECT_NEAR(m.info.bbox_obj[2], 2 * m.info.bbox_visib[2], 3);
  // Inside the image the counts agree, and visib_fract is exactly 1.
  const PatientTwin inside = Plate(0.0, z, 20.0);
  const BopObjectMasks c = ComputeBopObject(*cam, Rigid3::Identity(), inside, {0},
                                            Rasterize(*cam, Rigid3::Identity(), inside));
  EXPECT_EQ(c.info.px_count_all, c.info.px_count_visib);
  EXPECT_DOUBLE_EQ(c.info.visib_fract, 1.0);
}

class BopConformanceExport : public ::testing::Test {
 protected:
  void SetUp() override {
    project_ = std::make_unique<testing::SynthProject>(
        testing::MakeSynthProject(std::string("bopconf_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()));
  }
  void TearDown() override { fs::remove_all(project_->dir); }
  std::unique_ptr<testing::SynthProject> project_;
};

TEST_F(BopConformanceExport, RecentredModelsReprojectLikeTheTwin) {
  const fs::path out = project_->dir / "bop";
  auto r = Export(*project_, ExportFormat::kBop, out, /*per_structure=*/true, /*recentre=*/true);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->manifest_path, (out / "manifest.json").string());
  const nlohmann::json manifest = ReadJson(out / "manifest.json");
  EXPECT_TRUE(manifest["recentred"].get<bool>());
  auto scene = ReadBopScene((out / "train" / BopId(static_cast<int>(project_->sequence.id))).string());
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  auto models = ReadBopModelsInfo((out / "models/models_info.json").string());
  ASSERT_TRUE(models.ok());
  auto twin = LoadTwin((project_->dir / "scene/twin/twin.json").string());
  ASSERT_TRUE(twin.ok()) << twin.status().message();
  const CameraModel cam = SequenceCamera(project_->sequence).WithoutDistortion();
  ASSERT_EQ(manifest["objects"].size(), twin->structures.size());
  int compared = 0;
  for (const nlohmann::json& o : manifest["objects"]) {
    const int obj_id = o["obj_id"];
    // BOP's convention: the model's bounding box is centred at the origin.
    const BopModelInfo& info = models->at(obj_id);
    EXPECT_TRUE((info.min + 0.5 * info.size).isZero(1e-3)) << "obj " << obj_id;
    const auto t = o["model_from_twin"]["t"].get<std::vector<double>>();
    EXPECT_GT(Eigen::Vector3d(t[0], t[1], t[2]).norm(), 0.1) << "the synthetic organ is not centred at its origin";
    auto model = LoadMesh((out / "models" / ("obj_" + BopId(obj_id) + ".ply")).string());
    ASSERT_TRUE(model.ok());
    const TriangleMesh& twin_mesh = twin->structures.at(obj_id - 1).mesh;
    ASSERT_EQ(model->positions.size(), twin_mesh.positions.size());
    for (int im : {0, 12}) {
      const BopGt& gt = scene->gt.at(im).at(obj_id - 1);
      ASSERT_EQ(gt.obj_id, obj_id);
      const Rigid3& cam_from_twin = project_->gt.frames[im].cam_from_twin;
      for (size_t v = 0; v < model->positions.size(); v += 97) {
        const Eigen::Vector2d a = cam.Project(gt.cam_from_model * model->positions[v].cast<double>());
        const Eigen::Vector2d b = cam.Project(cam_from_twin * twin_mesh.positions[v].cast<double>());
        ASSERT_LT((a - b).norm(), 1e-3) << "obj " << obj_id << " image " << im << " vertex " << v;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 20);
}

TEST_F(BopConformanceExport, EveryTwinBringsItsOwnModels) {
  const SequenceRecord second = AddSecondSequence(*project_, "small", 0.5f);
  const fs::path out = project_->dir / "bop";
  auto r = Export(*project_, ExportFormat::kBop, out, /*per_structure=*/true);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const nlohmann::json manifest = ReadJson(out / "manifest.json");
  auto models = ReadBopModelsInfo((out / "models/models_info.json").string());
  ASSERT_TRUE(models.ok());
  const size_t n = manifest["objects"].size() / 2;
  ASSERT_GE(n, 1u);
  ASSERT_EQ(models->size(), 2 * n);
  // Object k of the second twin is object k of the first at half the size.
  for (size_t k = 1; k <= n; ++k)
    EXPECT_NEAR(models->at(static_cast<int>(n + k)).diameter, 0.5 * models->at(static_cast<int>(k)).diameter,
                1e-3 * models->at(static_cast<int>(k)).diameter);
  auto scene2 = ReadBopScene((out / "train" / BopId(static_cast<int>(second.id))).string());
  ASSERT_TRUE(scene2.ok()) << scene2.status().message();
  for (const BopGt& gt : scene2->gt.at(12)) EXPECT_GT(gt.obj_id, static_cast<int>(n));
  auto scene1 = ReadBopScene((out / "train" / BopId(static_cast<int>(project_->sequence.id))).string());
  ASSERT_TRUE(scene1.ok());
  for (const BopGt& gt : scene1->gt.at(12)) EXPECT_LE(gt.obj_id, static_cast<int>(n));
  // The independent checker accepts the two-twin layout.
  if (std::system("python3 -c 'import json, zlib' >/dev/null 2>&1") == 0) {
    const std::string cmd = "python3 '" + std::string(TWINLABEL_SOURCE_DIR) + "/tools/check_bop_layout.py' '" +
                            out.string() + "' >/dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  // Merged, each twin is one object.
  auto merged = Export(*project_, ExportFormat::kBop, project_->dir / "bop_merged");
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  auto merged_models = ReadBopModelsInfo((project_->dir / "bop_merged/models/models_info.json").string());
  ASSERT_TRUE(merged_models.ok());
  ASSERT_EQ(merged_models->size(), 2u);
  EXPECT_NEAR(merged_models->at(2).diameter, 0.5 * merged_models->at(1).diameter, 1e-3 * merged_models->at(1).diameter);
}

TEST_F(BopConformanceExport, SequenceNamesThatShareAFolderGetTheirOwn) {
  const SequenceRecord first = AddSecondSequence(*project_, "cam a", 1.0f);
  const SequenceRecord second = AddSecondSequence(*project_, "Cam_A", 1.0f);
  const fs::path out = project_->dir / "reg";
  auto r = Export(*project_, ExportFormat::kRegression, out);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const nlohmann::json manifest = ReadJson(out / "manifest.json");
  std::map<std::string, std::set<std::string>> folders;  // sequence -> image folders
  for (const nlohmann::json& f : manifest["frames"]) {
    const std::string image = f["image"];
    folders[f["sequence"]].insert(image.substr(0, image.rfind('/')));
    EXPECT_TRUE(fs::exists(out / image)) << image;
  }
  ASSERT_EQ(folders.size(), 3u);
  ASSERT_EQ(folders["cam a"].size(), 1u);
  ASSERT_EQ(folders["Cam_A"].size(), 1u);
  EXPECT_NE(export_util::SafeName(*folders["cam a"].begin()), export_util::SafeName(*folders["Cam_A"].begin()));
  EXPECT_EQ(*folders["Cam_A"].begin(), "images/Cam_A_" + std::to_string(second.id));
  // CSV: one pose-track JSON each.
  auto csv = Export(*project_, ExportFormat::kCsv, project_->dir / "csv");
  ASSERT_TRUE(csv.ok()) << csv.status().message();
  EXPECT_TRUE(fs::exists(project_->dir / "csv" / ("cam_a_" + std::to_string(first.id) + ".pose_track.json")));
  EXPECT_TRUE(fs::exists(project_->dir / "csv" / ("Cam_A_" + std::to_string(second.id) + ".pose_track.json")));
}

TEST(ExportFileNames, ClashesGetIdsAndUnsafeNamesStayInside) {
  auto names = export_util::SequenceFileNames({{"a b", 1}, {"a_b", 2}, {"c", 3}, {"../x", 4}}, "images/");
  ASSERT_TRUE(names.ok()) << names.status().message();
  EXPECT_EQ(*names, (std::vector<std::string>{"images/a_b_1", "images/a_b_2", "images/c", "images/.._x"}));
  // "a_b_1" as a name of its own clashes with the suffixed "a b": refused, naming both.
  auto clash = export_util::SequenceFileNames({{"a b", 1}, {"a_b", 2}, {"a_b_1", 3}}, "");
  ASSERT_FALSE(clash.ok());
  EXPECT_NE(clash.status().message().find("'a_b_1'"), std::string::npos) << clash.status().message();
}

TEST_F(BopConformanceExport, ResumeRefusesAChangedKDefault) {
  const fs::path out = project_->dir / "reg";
  auto first = Export(*project_, ExportFormat::kRegression, out);
  ASSERT_TRUE(first.ok()) << first.status().message();
  auto again = Export(*project_, ExportFormat::kRegression, out);  // unchanged: resumes
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->frames_written, 0);
  EXPECT_EQ(again->frames_verified_existing, first->frames_written);
  ASSERT_TRUE(project_->store->SetSetting("export.K_default", "40 0 15.5 0 40 15.5 0 0 1").ok());
  auto changed = Export(*project_, ExportFormat::kRegression, out);
  ASSERT_FALSE(changed.ok());
  EXPECT_NE(changed.status().message().find("K_default"), std::string::npos) << changed.status().message();
  // Another output size is refused too (even with the K_default of the first run restored) ...
  DatasetExportOptions larger;
  larger.format = ExportFormat::kRegression;
  larger.out_dir = out.string();
  larger.size = 48;
  larger.filter.stride = 12;
  Job job;
  auto resized = ExportDataset(*project_->store, larger, job);
  ASSERT_FALSE(resized.ok());
  EXPECT_NE(resized.status().message().find("size: was 32, now 48"), std::string::npos) << resized.status().message();
  // ... and an image folder without a record of how its images were made.
  fs::remove(out / "export_state.json");
  auto legacy = Export(*project_, ExportFormat::kRegression, out);
  ASSERT_FALSE(legacy.ok());
  EXPECT_NE(legacy.status().message().find("no record"), std::string::npos) << legacy.status().message();
  // Without images (a run that stopped before writing any) a changed K_default binds nothing: exported afresh.
  fs::remove_all(out / "images");
  auto fresh = Export(*project_, ExportFormat::kRegression, out);
  ASSERT_TRUE(fresh.ok()) << fresh.status().message();
  EXPECT_EQ(fresh->frames_verified_existing, 0);
  EXPECT_EQ(ReadJson(out / "export_state.json")["global"]["K_default"][0].get<double>(), 40.0);
}

TEST_F(BopConformanceExport, ResumeRefusesAChangedCamera) {
  const fs::path out = project_->dir / "bop";
  auto first = Export(*project_, ExportFormat::kBop, out);
  ASSERT_TRUE(first.ok()) << first.status().message();
  const SequenceRecord& s = project_->sequence;
  ASSERT_TRUE(project_->store->SetSequenceCalibration(s.id, project_->store->ResolvePath(s.calibration_path), s.fx * 1.1, s.fy * 1.1, s.cx, s.cy, s.dist).ok());
  auto changed = Export(*project_, ExportFormat::kBop, out);
  ASSERT_FALSE(changed.ok());
  EXPECT_NE(changed.status().message().find("camera"), std::string::npos) << changed.status().message();
  // The new camera exports into a fresh folder.
  auto fresh = Export(*project_, ExportFormat::kBop, project_->dir / "bop2");
  ASSERT_TRUE(fresh.ok()) << fresh.status().message();
  EXPECT_EQ(fresh->frames_verified_existing, 0);
}

}  // namespace
}  // namespace twinlabel
