#include "labelling/project_schema.h"

#include <nlohmann/json.hpp>

#include "core/rigid3.h"
#include "labelling/project_types.h"
#include "labelling/sqlite_db.h"

namespace twinlabel::schema {
namespace {

// Version 1. Poses are qw,qx,qy,qz,tx,ty,tz (cam_from_twin, mm); sources are PoseSource codes (see the
// pose_sources lookup table); times are ISO 8601 UTC text; paths are relative to the project file's folder.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE settings (
  key TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE schema_migrations (
  version INTEGER PRIMARY KEY,
  applied_at TEXT NOT NULL,
  description TEXT NOT NULL
);

CREATE TABLE pose_sources (
  code INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE
);

CREATE TABLE twins (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  description_path TEXT NOT NULL,
  has_prototype INTEGER NOT NULL DEFAULT 0,
  proto_qw REAL, proto_qx REAL, proto_qy REAL, proto_qz REAL,
  proto_tx REAL, proto_ty REAL, proto_tz REAL
);

CREATE TABLE twin_structures (
  twin_id INTEGER NOT NULL REFERENCES twins(id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  name TEXT NOT NULL,
  role TEXT NOT NULL,
  file TEXT NOT NULL,
  color_r REAL NOT NULL, color_g REAL NOT NULL, color_b REAL NOT NULL,
  opacity REAL NOT NULL,
  visible INTEGER NOT NULL,
  PRIMARY KEY (twin_id, position)
) WITHOUT ROWID;

CREATE TABLE sequences (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  video_path TEXT NOT NULL,
  calibration_path TEXT NOT NULL DEFAULT '',
  twin_id INTEGER REFERENCES twins(id),
  patient_id TEXT NOT NULL DEFAULT '',
  side TEXT NOT NULL DEFAULT '' CHECK (side IN ('', 'left', 'right')),
  fps REAL NOT NULL DEFAULT 0,
  frame_count INTEGER NOT NULL DEFAULT 0,
  width INTEGER NOT NULL DEFAULT 0,
  height INTEGER NOT NULL DEFAULT 0,
  fx REAL NOT NULL DEFAULT 0, fy REAL NOT NULL DEFAULT 0, cx REAL NOT NULL DEFAULT 0, cy REAL NOT NULL DEFAULT 0,
  dist TEXT NOT NULL DEFAULT '[]',
  created_at TEXT NOT NULL
);

CREATE TABLE keyframes (
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  frame INTEGER NOT NULL CHECK (frame >= 0),
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  source INTEGER NOT NULL REFERENCES pose_sources(code),
  author TEXT NOT NULL,
  created_at TEXT NOT NULL,
  modified_at TEXT NOT NULL,
  note TEXT NOT NULL DEFAULT '',
  phase TEXT NOT NULL DEFAULT '' CHECK (phase IN ('', 'kidney_exposure', 'vascular_dissection',
      'tumour_identification', 'tumour_resection', 'reconstruction')),
  PRIMARY KEY (sequence_id, frame)
) WITHOUT ROWID;

CREATE TABLE frame_poses (
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  frame INTEGER NOT NULL CHECK (frame >= 0),
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  source INTEGER NOT NULL REFERENCES pose_sources(code),
  inliers INTEGER,
  inlier_ratio REAL,
  reprojection_px REAL,
  visible_fraction REAL,
  confidence REAL,
  PRIMARY KEY (sequence_id, frame)
) WITHOUT ROWID;

CREATE TABLE anomalies (
  id INTEGER PRIMARY KEY,
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  type TEXT NOT NULL,
  first_frame INTEGER NOT NULL,
  last_frame INTEGER NOT NULL,
  severity REAL NOT NULL,
  value REAL NOT NULL,
  review TEXT NOT NULL DEFAULT 'open' CHECK (review IN ('open', 'accepted', 'fixed', 'excluded')),
  note TEXT NOT NULL DEFAULT '',
  author TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL,
  modified_at TEXT NOT NULL
);
CREATE INDEX anomalies_by_sequence ON anomalies (sequence_id, first_frame);

CREATE TABLE audit_log (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  time TEXT NOT NULL,
  author TEXT NOT NULL,
  action TEXT NOT NULL,
  target TEXT NOT NULL,
  before_json TEXT NOT NULL,
  after_json TEXT NOT NULL
);
CREATE TRIGGER audit_log_no_update BEFORE UPDATE ON audit_log
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TRIGGER audit_log_no_delete BEFORE DELETE ON audit_log
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
)sql";

void FillPoseSources(sqlite3* db) {
  sqlite::Statement insert(db, "INSERT OR REPLACE INTO pose_sources (code, name) VALUES (?, ?)");
  for (int i = 0; i < kNumPoseSources; ++i) {
    insert.BindInt(1, i).BindText(2, PoseSourceName(static_cast<PoseSource>(i)));
    insert.Run();
    insert.Reset();
  }
}

// Version 0 was the prototype layout (no user_version, application_id already set):
//   settings(key, value), sequences(id, name, video_path, fps, frame_count),
//   keyframes(sequence_id, frame, pose_json, author, note) with pose_json = {"R": [9 row-major], "t": [3]}.
// Step 0 -> 1 builds the v1 tables and converts the JSON poses to quaternion columns.
void MigrateV0ToV1(sqlite3* db) {
  sqlite::Exec(db,
               "ALTER TABLE settings RENAME TO settings_v0;"
               "ALTER TABLE sequences RENAME TO sequences_v0;"
               "ALTER TABLE keyframes RENAME TO keyframes_v0;");
  sqlite::Exec(db, kSchemaV1);  // later steps add their own changes
  FillPoseSources(db);
  sqlite::Exec(db,
               "INSERT INTO settings (key, value) SELECT key, COALESCE(value, '') FROM settings_v0;"
               "INSERT INTO sequences (id, name, video_path, fps, frame_count, created_at) "
               "  SELECT id, COALESCE(name, 'sequence' || id), COALESCE(video_path, ''), COALESCE(fps, 0), "
               "         COALESCE(frame_count, 0), '' FROM sequences_v0;");
  sqlite::Statement read(db, "SELECT sequence_id, frame, pose_json, COALESCE(author, ''), COALESCE(note, '') "
                             "FROM keyframes_v0 ORDER BY sequence_id, frame");
  sqlite::Statement write(db,
                          "INSERT INTO keyframes (sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, source, author, "
                          "created_at, modified_at, note) VALUES (?,?,?,?,?,?,?,?,?,?,?,'','',?)");
  while (read.Step()) {
    const int64_t frame = read.Int(1);
    Rigid3 pose;
    try {
      const nlohmann::json j = nlohmann::json::parse(read.Text(2));
      pose = Rigid3::FromRowMajor(j.at("R").get<std::array<double, 9>>(),
                                  Eigen::Vector3d(j.at("t")[0].get<double>(), j.at("t")[1].get<double>(),
                                                  j.at("t")[2].get<double>()));
    } catch (const std::exception& e) {
      throw sqlite::SqliteError(SQLITE_CORRUPT, "migration v0 -> v1: keyframe " + std::to_string(frame) +
                                                    " has an unreadable pose (" + e.what() + ")");
    }
    if (!pose.IsValid())
      throw sqlite::SqliteError(SQLITE_CORRUPT,
                                "migration v0 -> v1: keyframe " + std::to_string(frame) + " has a NaN/inf pose");
    const Eigen::Quaterniond& q = pose.rotation;
    write.BindInt(1, read.Int(0)).BindInt(2, frame);
    write.BindReal(3, q.w()).BindReal(4, q.x()).BindReal(5, q.y()).BindReal(6, q.z());
    write.BindReal(7, pose.translation.x()).BindReal(8, pose.translation.y()).BindReal(9, pose.translation.z());
    write.BindInt(10, static_cast<int>(PoseSource::kManual)).BindText(11, read.Text(3)).BindText(12, read.Text(4));
    write.Run();
    write.Reset();
  }
  sqlite::Exec(db, "DROP TABLE keyframes_v0; DROP TABLE sequences_v0; DROP TABLE settings_v0;");
}

// Version 2: the forward/backward disagreement of fused frames, and where each track arrives at the keyframe
// it runs to (from_keyframe < keyframe: the forward track of the interval before it; > : the backward track of
// the interval after it), so that the anomaly check can judge tracks and keyframes against each other.
constexpr const char* kSchemaV2Delta = R"sql(
ALTER TABLE frame_poses ADD COLUMN disagreement_mm REAL;

CREATE TABLE track_arrivals (
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  keyframe INTEGER NOT NULL CHECK (keyframe >= 0),
  from_keyframe INTEGER NOT NULL CHECK (from_keyframe >= 0 AND from_keyframe <> keyframe),
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  residual_mm REAL NOT NULL,
  PRIMARY KEY (sequence_id, keyframe, from_keyframe)
) WITHOUT ROWID;
)sql";

void MigrateV1ToV2(sqlite3* db) { sqlite::Exec(db, kSchemaV2Delta); }

// Version 3: the right view of stereo sequences (one row per stereo sequence; mono sequences have none). A v2
// file gains the empty table; a v3 file is refused by v2 builds (newer schema), so they never miss a right view.
constexpr const char* kSchemaV3Delta = R"sql(
CREATE TABLE sequence_stereo (
  sequence_id INTEGER PRIMARY KEY REFERENCES sequences(id) ON DELETE CASCADE,
  layout TEXT NOT NULL DEFAULT 'two-files' CHECK (layout IN ('two-files')),
  right_video_path TEXT NOT NULL CHECK (right_video_path <> ''),
  calibration_path TEXT NOT NULL DEFAULT ''
);
)sql";

void MigrateV2ToV3(sqlite3* db) { sqlite::Exec(db, kSchemaV3Delta); }

// Version 4: tracking states and reviews that survive re-detection. frame_poses.reacquired marks the poses that
// re-acquisition found after a loss (descriptor matching against the view database, not frame-to-frame tracking);
// track_gaps holds the spans tracking wrote NO pose for, with why (the organ could not be seen, or was not found
// again), so a loss is a stored state rather than an absence; anomalies.reviewed_digest is a digest of the poses
// under a flag when it was reviewed, so that a re-check keeps the review while those poses are unchanged.
constexpr const char* kSchemaV4Delta = R"sql(
ALTER TABLE frame_poses ADD COLUMN reacquired INTEGER NOT NULL DEFAULT 0;
ALTER TABLE anomalies ADD COLUMN reviewed_digest TEXT NOT NULL DEFAULT '';

CREATE TABLE track_gaps (
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  first_frame INTEGER NOT NULL CHECK (first_frame >= 0),
  last_frame INTEGER NOT NULL CHECK (last_frame >= first_frame),
  reason TEXT NOT NULL,
  PRIMARY KEY (sequence_id, first_frame)
) WITHOUT ROWID;
)sql";

void MigrateV3ToV4(sqlite3* db) { sqlite::Exec(db, kSchemaV4Delta); }

// Version 5: contours an expert saw on a frame (the tumour's margin, the organ's occluding outline, a vessel), per
// sequence and frame, naming the twin structure they belong to. points: JSON [[x, y], ...] in raw (distorted) video
// pixels, first pixel's centre at (0, 0); closed: 1 for a closed outline, 0 for an open polyline.
constexpr const char* kSchemaV5Delta = R"sql(
CREATE TABLE observed_contours (
  id INTEGER PRIMARY KEY,
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  frame INTEGER NOT NULL CHECK (frame >= 0),
  structure TEXT NOT NULL CHECK (structure <> ''),
  points TEXT NOT NULL,
  closed INTEGER NOT NULL DEFAULT 1 CHECK (closed IN (0, 1)),
  author TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE INDEX observed_contours_by_frame ON observed_contours (sequence_id, frame);
)sql";

void MigrateV4ToV5(sqlite3* db) { sqlite::Exec(db, kSchemaV5Delta); }

// Version 6: keyframe poses proposed by the tool (labelling/keyframe_proposals.h), pending until an expert accepts
// (then a keyframe is written) or rejects them; never exported. Pose cam_from_twin (quaternion, mm); start: where
// the chain started ("learned", "tracked", ...); grade "high" | "review" | "not_trusted"; figures: JSON object of
// the verification figures; reasons: JSON array of strings.
constexpr const char* kSchemaV6Delta = R"sql(
CREATE TABLE keyframe_proposals (
  id INTEGER PRIMARY KEY,
  sequence_id INTEGER NOT NULL REFERENCES sequences(id) ON DELETE CASCADE,
  frame INTEGER NOT NULL CHECK (frame >= 0),
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  start TEXT NOT NULL,
  grade TEXT NOT NULL CHECK (grade IN ('high', 'review', 'not_trusted')),
  figures TEXT NOT NULL DEFAULT '{}',
  reasons TEXT NOT NULL DEFAULT '[]',
  state TEXT NOT NULL DEFAULT 'pending' CHECK (state IN ('pending', 'accepted', 'rejected')),
  note TEXT NOT NULL DEFAULT '',
  author TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL,
  modified_at TEXT NOT NULL
);
CREATE INDEX keyframe_proposals_by_frame ON keyframe_proposals (sequence_id, frame);
)sql";

void MigrateV5ToV6(sqlite3* db) { sqlite::Exec(db, kSchemaV6Delta); }

const Migration kMigrations[] = {
    {0, "v0 -> v1: quaternion pose columns, twins, per-frame poses, anomalies, audit log", MigrateV0ToV1},
    {1, "v1 -> v2: forward/backward disagreement per frame, track arrivals at keyframes", MigrateV1ToV2},
    {2, "v2 -> v3: right view and stereo calibration of stereo sequences", MigrateV2ToV3},
    {3, "v3 -> v4: re-acquired poses, tracking gaps, review digests of anomaly flags", MigrateV3ToV4},
    {4, "v4 -> v5: observed contours per frame", MigrateV4ToV5},
    {5, "v5 -> v6: keyframe proposals pending an expert's confirmation", MigrateV5ToV6},
};

}  // namespace

void CreateCurrent(sqlite3* db) {
  sqlite::Exec(db, kSchemaV1);
  sqlite::Exec(db, kSchemaV2Delta);
  sqlite::Exec(db, kSchemaV3Delta);
  sqlite::Exec(db, kSchemaV4Delta);
  sqlite::Exec(db, kSchemaV5Delta);
  sqlite::Exec(db, kSchemaV6Delta);
  FillPoseSources(db);
}

const Migration* Migrations(int* count) {
  *count = static_cast<int>(std::size(kMigrations));
  return kMigrations;
}

void MigrateToCurrent(sqlite3* db, int version, const std::string& now) {
  int depth = 0;
  sqlite::Transaction transaction(db, &depth);
  for (const Migration& m : kMigrations) {
    if (m.from < version) continue;
    if (m.from != version)
      throw sqlite::SqliteError(SQLITE_ERROR, "no migration from schema v" + std::to_string(version));
    m.apply(db);
    version = m.from + 1;
    sqlite::Statement record(db, "INSERT OR REPLACE INTO schema_migrations (version, applied_at, description) "
                                 "VALUES (?, ?, ?)");
    record.BindInt(1, version).BindText(2, now).BindText(3, m.description);
    record.Run();
  }
  if (version != kCurrentVersion)
    throw sqlite::SqliteError(SQLITE_ERROR, "no migration path to schema v" + std::to_string(kCurrentVersion));
  sqlite::Exec(db, "PRAGMA user_version = " + std::to_string(kCurrentVersion));
  transaction.Commit();
}

}  // namespace twinlabel::schema
