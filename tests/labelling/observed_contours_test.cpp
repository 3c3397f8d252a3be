// Observed contours in the project (schema v5): stored, refused with clear messages, audited, undoable, migrated
// from v4 files, and exported with the poses and the dataset manifests.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "labelling/contour_commands.h"
#include "labelling/dataset_export.h"
#include "labelling/pose_exchange.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/export_fixture.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

class ObservedContoursTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    project_ = new testing::SynthProject(testing::MakeSynthProject("contours", 24, 160, 128, 6, true));
  }
  static void TearDownTestSuite() {
    fs::remove_all(project_->dir);
    delete project_;
  }
  void SetUp() override {
    // Every test starts without contours.
    auto all = store().ListObservedContours(seq());
    ASSERT_TRUE(all.ok());
    for (const ObservedContour& c : *all) ASSERT_TRUE(store().DeleteObservedContour(c.id).ok());
  }
  static ProjectStore& store() { return *project_->store; }
  static int64_t seq() { return project_->sequence.id; }
  static ObservedContour Triangle(int64_t frame, const std::string& structure = "parenchyma") {
    ObservedContour c;
    c.sequence_id = seq();
    c.frame = frame;
    c.structure = structure;
    c.points_px = {{10, 10}, {60, 12}, {30, 50.5}};
    return c;
  }
  static testing::SynthProject* project_;
};
testing::SynthProject* ObservedContoursTest::project_ = nullptr;

TEST_F(ObservedContoursTest, StoresListsEditsAndDeletesWithAuditRows) {
  const int64_t audit_before = static_cast<int64_t>(store().ReadAudit()->size());
  auto id = store().AddObservedContour(Triangle(6));
  ASSERT_TRUE(id.ok()) << id.status().message();
  ObservedContour open = Triangle(12, "tumour_exophytic");
  open.closed = false;
  open.points_px.pop_back();
  ASSERT_TRUE(store().AddObservedContour(open).ok());
  auto listed = store().ListObservedContours(seq());
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 2u);
  EXPECT_EQ((*listed)[0].frame, 6);
  EXPECT_EQ((*listed)[0].author, store().author());
  EXPECT_FALSE((*listed)[0].created_at.empty());
  EXPECT_EQ((*listed)[0].points_px[2], Eigen::Vector2d(30, 50.5));
  EXPECT_FALSE((*listed)[1].closed);
  EXPECT_EQ(store().ListObservedContours(seq(), 7, 23)->size(), 1u);

  ObservedContour edit = (*listed)[0];
  edit.points_px[0] = {11, 9};
  edit.structure = "tumour_exophytic";
  ASSERT_TRUE(store().UpdateObservedContour(edit).ok());
  auto got = store().GetObservedContour(*id);
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ((*got)->structure, "tumour_exophytic");
  EXPECT_EQ((*got)->points_px[0], Eigen::Vector2d(11, 9));
  ASSERT_TRUE(store().DeleteObservedContour(*id).ok());
  EXPECT_FALSE(store().GetObservedContour(*id)->has_value());
  EXPECT_FALSE(store().DeleteObservedContour(*id).ok());  // gone

  auto audit = store().ReadAudit();
  ASSERT_TRUE(audit.ok());
  ASSERT_EQ(static_cast<int64_t>(audit->size()), audit_before + 4);
  const AuditEntry& added = (*audit)[static_cast<size_t>(audit_before)];
  EXPECT_EQ(added.action, "add_contour");
  EXPECT_EQ(added.before_json, "null");
  EXPECT_EQ(nlohmann::json::parse(added.after_json)["points"].size(), 3u);
  EXPECT_EQ(audit->back().action, "delete_contour");
  EXPECT_EQ(nlohmann::json::parse(audit->back().before_json)["structure"], "tumour_exophytic");
}

TEST_F(ObservedContoursTest, BadContoursAreRefusedAndNothingIsStored) {
  const size_t audit_before = store().ReadAudit()->size();
  auto expect_refused = [&](const ObservedContour& c, const std::string& words) {
    auto r = store().AddObservedContour(c);
    ASSERT_FALSE(r.ok()) << words;
    EXPECT_NE(r.status().message().find(words), std::string::npos) << r.status().message();
  };
  expect_refused(Triangle(6, "spleen"), "unknown structure 'spleen'");
  expect_refused(Triangle(24), "beyond the end");
  expect_refused(Triangle(-1), "negative");
  ObservedContour empty = Triangle(6);
  empty.points_px.clear();
  expect_refused(empty, "needs at least 3 points");
  ObservedContour two = Triangle(6);
  two.points_px.pop_back();
  expect_refused(two, "needs at least 3 points");
  ObservedContour nan = Triangle(6);
  nan.points_px[1].y() = std::nan("");
  expect_refused(nan, "NaN");
  ObservedContour outside = Triangle(6);
  outside.points_px[1] = {500, 10};
  expect_refused(outside, "outside the 160x128 image");
  ObservedContour nameless = Triangle(6, "");
  expect_refused(nameless, "structure name");
  EXPECT_TRUE(store().ListObservedContours(seq())->empty());
  EXPECT_EQ(store().ReadAudit()->size(), audit_before);
  ObservedContour bad_edit = Triangle(6);
  bad_edit.id = 999;
  EXPECT_FALSE(store().UpdateObservedContour(bad_edit).ok());
}

TEST_F(ObservedContoursTest, AddEditAndDeleteAreUndoable) {
  UndoStack history(store());
  auto add = MakeAddContour(Triangle(6));
  ObservedContourCommand* added = add.get();
  ASSERT_TRUE(history.Apply(std::move(add)).ok());
  const int64_t id = added->contour_id();
  ASSERT_GT(id, 0);
  EXPECT_EQ(history.UndoLabel(), "Add contour of parenchyma on frame 6");
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_TRUE(store().ListObservedContours(seq())->empty());
  ASSERT_TRUE(history.Redo().ok());
  auto back = store().GetObservedContour(id);
  ASSERT_TRUE(back.ok() && back->has_value());  // the redo brings it back under the same id

  // Two edits of one drag merge into one step; undo restores the points before the drag.
  ObservedContour moved = **back;
  moved.points_px[0] = {12, 12};
  auto e1 = MakeEditContour(moved);
  e1->set_merge_id(7);
  ASSERT_TRUE(history.Apply(std::move(e1)).ok());
  moved.points_px[0] = {14, 14};
  auto e2 = MakeEditContour(moved);
  e2->set_merge_id(7);
  ASSERT_TRUE(history.Apply(std::move(e2)).ok());
  EXPECT_EQ(history.NumUndoSteps(), 2u);
  EXPECT_EQ((*store().GetObservedContour(id))->points_px[0], Eigen::Vector2d(14, 14));
  ASSERT_TRUE(history.Undo().ok());
  EXPECT_EQ((*store().GetObservedContour(id))->points_px[0], Eigen::Vector2d(10, 10));

  // Delete and undo: the same contour again, author and time kept.
  const ObservedContour before = **store().GetObservedContour(id);
  ASSERT_TRUE(history.Apply(MakeDeleteContour(id)).ok());
  EXPECT_FALSE(store().GetObservedContour(id)->has_value());
  ASSERT_TRUE(history.Undo().ok());
  auto restored = store().GetObservedContour(id);
  ASSERT_TRUE(restored.ok() && restored->has_value());
  EXPECT_EQ((*restored)->created_at, before.created_at);
  EXPECT_EQ((*restored)->author, before.author);
  EXPECT_EQ((*restored)->points_px, before.points_px);
  EXPECT_FALSE(history.Apply(MakeDeleteContour(12345)).ok());

  auto audit = store().ReadAudit();
  ASSERT_TRUE(audit.ok());
  EXPECT_EQ(audit->back().action, "undo:delete_contour");
}

TEST_F(ObservedContoursTest, ExportedWithThePosesAndInTheDatasetManifests) {
  ASSERT_TRUE(store().AddObservedContour(Triangle(6)).ok());
  ASSERT_TRUE(store().AddObservedContour(Triangle(7, "tumour_exophytic")).ok());  // not a keyframe
  auto track = ExportPoseTrack(store(), project_->sequence, PoseSelection::kAll);
  ASSERT_TRUE(track.ok()) << track.status().message();
  ASSERT_TRUE(track->extra.contains("observed_contours"));
  const nlohmann::json& list = track->extra["observed_contours"];
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["frame"], 6);
  EXPECT_EQ(list[1]["structure"], "tumour_exophytic");
  EXPECT_EQ(list[0]["points"][2][1].get<double>(), 50.5);
  const std::string path = (project_->dir / "poses.json").string();
  ASSERT_TRUE(WritePoseTrack(path, *track).ok());
  auto read = ReadPoseTrack(path);
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(read->extra["observed_contours"], list);

  // Regression manifest: the keyframe's contour, mapped into the exported image; the CSV format's pose-track JSON
  // keeps the contours of exported frames.
  DatasetExportOptions o;
  o.format = ExportFormat::kRegression;
  o.size = 64;
  o.out_dir = (project_->dir / "reg").string();
  Job job;
  auto r = ExportDataset(store(), o, job);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::ifstream in(project_->dir / "reg/manifest.json");
  const nlohmann::json manifest = nlohmann::json::parse(in);
  int with_contours = 0;
  for (const nlohmann::json& f : manifest["frames"]) {
    if (!f.contains("observed_contours")) continue;
    ++with_contours;
    EXPECT_EQ(f["frame"], 6);
    const nlohmann::json& p = f["observed_contours"][0]["points"];
    ASSERT_EQ(p.size(), 3u);
    // 160x128 into 64x64: the points shrink with the image (standardised with the default intrinsics).
    EXPECT_LT(p[1][0].get<double>(), 60.0);
    EXPECT_GT(p[1][0].get<double>(), 0.0);
  }
  EXPECT_EQ(with_contours, 1);
  o.format = ExportFormat::kCsv;
  o.out_dir = (project_->dir / "csv").string();
  Job job2;
  ASSERT_TRUE(ExportDataset(store(), o, job2).ok());
  auto csv_track = ReadPoseTrack((project_->dir / "csv" / (project_->sequence.name + ".pose_track.json")).string());
  ASSERT_TRUE(csv_track.ok()) << csv_track.status().message();
  ASSERT_EQ(csv_track->extra["observed_contours"].size(), 1u);  // frame 7 has no exported pose
  EXPECT_EQ(csv_track->extra["observed_contours"][0]["frame"], 6);
}

TEST(ObservedContoursSchema, Version4ProjectsMigrate) {
  testing_util::TempDir dir;
  const std::string path = dir.File("v4.twinlabel");
  int64_t seq = 0;
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok());
    SequenceRecord s;
    s.name = "s";
    s.video_path = "s.mp4";
    s.frame_count = 50;
    s.width = 64;
    s.height = 48;
    auto id = (*store)->AddSequence(s);
    ASSERT_TRUE(id.ok()) << id.status().message();
    seq = *id;
  }
  EXPECT_EQ(ProjectStore::SchemaVersion(), 6);
  // Back to the v4 layout: no observed_contours table (nor v6's keyframe_proposals).
  testing_util::RawExec(path, "PRAGMA journal_mode = DELETE; DROP TABLE keyframe_proposals; "
                              "DROP INDEX observed_contours_by_frame; "
                              "DROP TABLE observed_contours; PRAGMA user_version = 4;");
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_TRUE(fs::exists(path + ".v4.bak"));
  ObservedContour c;
  c.sequence_id = seq;
  c.frame = 3;
  c.structure = "anything";  // the sequence has no twin to check the name against
  c.points_px = {{1, 1}, {20, 2}, {5, 30}};
  auto id = (*store)->AddObservedContour(c);
  ASSERT_TRUE(id.ok()) << id.status().message();
  EXPECT_EQ((*store)->ListObservedContours(seq)->size(), 1u);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT description FROM schema_migrations WHERE version = 5", -1, &stmt, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_NE(std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0))).find("observed contours"),
            std::string::npos);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
}

}  // namespace
}  // namespace twinlabel
