// The project file itself: migration, refusal of foreign and newer files, read-only files, WAL concurrency.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "labelling/project_store.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::ReadBytes;
using testing_util::RawExec;
using testing_util::TempDir;

int64_t MakeSequence(ProjectStore& store, int64_t frames) {
  SequenceRecord s;
  s.video_path = "video.mp4";
  s.frame_count = frames;
  auto id = store.AddSequence(s);
  EXPECT_TRUE(id.ok()) << id.status().message();
  return id.ok() ? *id : 0;
}

TEST(ProjectFile, MigratesVersion0Forward) {
  TempDir dir;
  const std::string path = dir.File("old.twinlabel");
  // The prototype layout of schema v0, written by hand: JSON poses, no user_version.
  RawExec(path,
          "PRAGMA application_id = 1415007820;"  // 0x54574E4C "TWNL"
          "CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT);"
          "CREATE TABLE sequences (id INTEGER PRIMARY KEY, name TEXT, video_path TEXT, fps REAL, frame_count INTEGER);"
          "CREATE TABLE keyframes (sequence_id INTEGER, frame INTEGER, pose_json TEXT, author TEXT, note TEXT,"
          "  PRIMARY KEY (sequence_id, frame));"
          "INSERT INTO settings VALUES ('author', 'carol');"
          "INSERT INTO sequences VALUES (1, 'case7', 'case7.mp4', 30.0, 900);"
          "INSERT INTO keyframes VALUES (1, 0, '{\"R\": [1,0,0, 0,1,0, 0,0,1], \"t\": [1, 2, 95]}', 'carol', 'start');"
          "INSERT INTO keyframes VALUES (1, 450, '{\"R\": [0,-1,0, 1,0,0, 0,0,1], \"t\": [0, 0, 80]}', 'dan', '');");
  const std::string old_bytes = ReadBytes(path);
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_EQ((*store)->author(), "carol");
  auto seq = (*store)->FindSequence("case7");
  ASSERT_TRUE(seq.ok()) << seq.status().message();
  EXPECT_EQ(seq->frame_count, 900);
  EXPECT_DOUBLE_EQ(seq->fps, 30.0);
  auto keys = (*store)->ListKeyframes(seq->id);
  ASSERT_TRUE(keys.ok());
  ASSERT_EQ(keys->size(), 2u);
  EXPECT_EQ((*keys)[0].note, "start");
  EXPECT_NEAR(((*keys)[0].cam_from_twin.translation - Eigen::Vector3d(1, 2, 95)).norm(), 0, 1e-12);
  const Eigen::Vector3d x = (*keys)[1].cam_from_twin * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR((x - Eigen::Vector3d(0, 1, 80)).norm(), 0, 1e-12);
  EXPECT_EQ((*keys)[1].author, "dan");
  // The migrated file works like a new one, and the old one was kept.
  KeyframeRecord k;
  k.sequence_id = seq->id;
  k.frame = 10;
  EXPECT_TRUE((*store)->PutKeyframe(k).ok());
  EXPECT_EQ(ReadBytes(path + ".v0.bak").substr(0, 16), old_bytes.substr(0, 16));
  store->reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT version, description FROM schema_migrations ORDER BY version", -1, &stmt,
                               nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), 1);
  EXPECT_NE(std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 1))).find("v0 -> v1"),
            std::string::npos);
  sqlite3_finalize(stmt);
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), ProjectStore::SchemaVersion());
  sqlite3_finalize(stmt);
  sqlite3_close(db);
}

TEST(ProjectFile, MigratesVersion1ForwardKeepingPoses) {
  TempDir dir;
  const std::string path = dir.File("v1.twinlabel");
  std::mt19937 rng(5);
  const Rigid3 pose = RandomPose(rng);
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok());
    const int64_t seq = MakeSequence(**store, 100);
    FramePose p;
    p.frame = 7;
    p.cam_from_twin = pose;
    p.quality.confidence = 0.9;
    ASSERT_TRUE((*store)->WriteFramePoses(seq, {p}).ok());
  }
  // Back to the v1 layout: no disagreement column, no arrivals table (and no v3 stereo table, no v4 gaps table,
  // re-acquired column or review digest, no v5 observed contours, no v6 keyframe proposals).
  RawExec(path, "PRAGMA journal_mode = DELETE; DROP TABLE keyframe_proposals; DROP TABLE observed_contours;"
                "DROP TABLE track_arrivals; DROP TABLE sequence_stereo;"
                "DROP TABLE track_gaps; ALTER TABLE frame_poses DROP COLUMN reacquired;"
                "ALTER TABLE anomalies DROP COLUMN reviewed_digest;"
                "ALTER TABLE frame_poses DROP COLUMN disagreement_mm; PRAGMA user_version = 1;");
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_TRUE(std::filesystem::exists(path + ".v1.bak"));
  auto poses = (*store)->ReadFramePoses(1);
  ASSERT_TRUE(poses.ok()) << poses.status().message();
  ASSERT_EQ(poses->size(), 1u);
  EXPECT_LT(RotationDistance((*poses)[0].cam_from_twin, pose), 1e-12);
  EXPECT_TRUE(std::isnan((*poses)[0].quality.disagreement_mm));
  EXPECT_TRUE((*store)->WriteTrackArrivals(1, {TrackArrival{50, 7, pose, 1.0}}).ok());
}

TEST(ProjectFile, BrokenVersion0IsLeftUnchanged) {
  TempDir dir;
  const std::string path = dir.File("broken.twinlabel");
  RawExec(path,
          "PRAGMA application_id = 1415007820;"
          "CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT);"
          "CREATE TABLE sequences (id INTEGER PRIMARY KEY, name TEXT, video_path TEXT, fps REAL, frame_count INTEGER);"
          "CREATE TABLE keyframes (sequence_id INTEGER, frame INTEGER, pose_json TEXT, author TEXT, note TEXT);"
          "INSERT INTO sequences VALUES (1, 's', 's.mp4', 30.0, 900);"
          "INSERT INTO keyframes VALUES (1, 5, 'not json', 'x', '');");
  auto store = ProjectStore::Open(path);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("keyframe 5"), std::string::npos) << store.status().message();
  // The migration rolled back: still v0, old tables intact, and a second attempt fails the same way.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT pose_json FROM keyframes", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  EXPECT_FALSE(ProjectStore::Open(path).ok());
}

TEST(ProjectFile, NewerSchemaIsRefusedAndUntouched) {
  TempDir dir;
  const std::string path = dir.File("future.twinlabel");
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok());
  }
  RawExec(path, "PRAGMA journal_mode = DELETE; PRAGMA user_version = 99;");
  const std::string before = ReadBytes(path);
  ASSERT_FALSE(before.empty());
  for (OpenMode mode : {OpenMode::kReadWrite, OpenMode::kReadOnly}) {
    auto store = ProjectStore::Open(path, mode);
    ASSERT_FALSE(store.ok());
    EXPECT_NE(store.status().message().find("newer twinlabel"), std::string::npos) << store.status().message();
    EXPECT_NE(store.status().message().find("v99"), std::string::npos);
  }
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
}

TEST(ProjectFile, NonProjectFilesAreRefusedAndUntouched) {
  TempDir dir;
  const std::string text = dir.File("notes.twinlabel");
  std::ofstream(text) << "these are my notes, not a database\n";
  const std::string empty = dir.File("empty.twinlabel");
  std::ofstream{empty};
  const std::string foreign = dir.File("other_app.twinlabel");
  RawExec(foreign, "CREATE TABLE things (a, b); INSERT INTO things VALUES (1, 2);");
  for (const std::string& path : {text, empty, foreign}) {
    const std::string before = ReadBytes(path);
    auto store = ProjectStore::Open(path);
    ASSERT_FALSE(store.ok()) << path;
    EXPECT_NE(store.status().message().find("not a twinlabel project"), std::string::npos)
        << store.status().message();
    EXPECT_NE(store.status().message().find("not changed"), std::string::npos);
    EXPECT_EQ(ReadBytes(path), before) << path;
    EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  }
  EXPECT_FALSE(ProjectStore::Open(dir.File("missing.twinlabel")).ok());
  EXPECT_FALSE(ProjectStore::Open(dir.path().string()).ok());  // a folder
}

TEST(ProjectFile, ReadOnlyOpensAndRefusesWritesClearly) {
  TempDir dir;
  const std::string path = dir.File("p.twinlabel");
  int64_t seq = 0;
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok());
    seq = MakeSequence(**store, 100);
    KeyframeRecord k;
    k.sequence_id = seq;
    k.frame = 7;
    ASSERT_TRUE((*store)->PutKeyframe(k).ok());
  }
  {
    auto store = ProjectStore::Open(path, OpenMode::kReadOnly);
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->read_only());
    EXPECT_EQ((*store)->ListKeyframes(seq)->size(), 1u);
    KeyframeRecord k;
    k.sequence_id = seq;
    k.frame = 8;
    Status s = (*store)->PutKeyframe(k);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("read-only"), std::string::npos) << s.message();
  }
  const std::string before = ReadBytes(path);
  std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::group_read |
                                         std::filesystem::perms::others_read);
  {
    auto store = ProjectStore::Open(path);  // asks for read-write
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->read_only());
    EXPECT_NE((*store)->read_only_reason().find("not writable"), std::string::npos);
    EXPECT_EQ((*store)->ListKeyframes(seq)->size(), 1u);
    Status s = (*store)->WriteFramePoses(seq, {FramePose{}});
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("read-only"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("permissions"), std::string::npos) << s.message();
    EXPECT_FALSE((*store)->SetSetting("author", "eve").ok());
    EXPECT_FALSE((*store)->DeleteKeyframe(seq, 7).ok());
  }
  EXPECT_EQ(ReadBytes(path), before);
  std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
}

TEST(ProjectFile, ReaderIsNotBlockedByAnOpenWriteTransaction) {
  TempDir dir;
  const std::string path = dir.File("p.twinlabel");
  auto writer = ProjectStore::Create(path);
  ASSERT_TRUE(writer.ok());
  const int64_t seq = MakeSequence(**writer, 1000);
  std::vector<FramePose> first(100);
  for (int i = 0; i < 100; ++i) first[i].frame = i;
  ASSERT_TRUE((*writer)->WriteFramePoses(seq, first).ok());
  // Another process holds a write transaction with uncommitted rows.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw, "BEGIN IMMEDIATE; DELETE FROM frame_poses WHERE frame < 50;", nullptr, nullptr, nullptr),
            SQLITE_OK);
  auto reader = ProjectStore::Open(path, OpenMode::kReadOnly);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  const auto t0 = std::chrono::steady_clock::now();
  auto count = (*reader)->CountFramePoses(seq);
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(count.ok()) << count.status().message();
  EXPECT_EQ(*count, 100);  // the committed snapshot
  EXPECT_LT(waited_s, 1.0);
  ASSERT_EQ(sqlite3_exec(raw, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  EXPECT_EQ(*(*reader)->CountFramePoses(seq), 50);
}

TEST(ProjectFile, ConcurrentReaderSeesOnlyWholeBatches) {
  TempDir dir;
  const std::string path = dir.File("p.twinlabel");
  auto writer = ProjectStore::Create(path);
  ASSERT_TRUE(writer.ok());
  constexpr int kBatch = 2000, kBatches = 15;
  const int64_t seq = MakeSequence(**writer, kBatch * kBatches);
  auto reader = ProjectStore::Open(path);
  ASSERT_TRUE(reader.ok());
  std::atomic<bool> done{false};
  std::atomic<int> reads{0}, torn{0}, errors{0};
  std::thread read_thread([&] {
    while (!done) {
      auto poses = (*reader)->ReadFramePoses(seq);
      if (!poses.ok()) {
        ++errors;
        continue;
      }
      if (poses->size() % kBatch != 0) ++torn;
      ++reads;
    }
  });
  std::mt19937 rng(5);
  for (int b = 0; b < kBatches; ++b) {
    std::vector<FramePose> batch(kBatch);
    for (int i = 0; i < kBatch; ++i) {
      batch[i].frame = b * kBatch + i;
      batch[i].cam_from_twin = RandomPose(rng);
    }
    ASSERT_TRUE((*writer)->WriteFramePoses(seq, batch).ok());
  }
  done = true;
  read_thread.join();
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(torn.load(), 0);
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(*(*reader)->CountFramePoses(seq), kBatch * kBatches);
}

}  // namespace
}  // namespace twinlabel
