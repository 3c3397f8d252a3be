// ProjectStore: anomaly flags and their review state.
#include <cmath>
#include <nlohmann/json.hpp>

#include "labelling/project_store.h"
#include "labelling/record_json.h"
#include "labelling/review_digest.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

constexpr const char* kAnomalyColumns =
    "id, sequence_id, type, first_frame, last_frame, severity, value, review, note, author, created_at, modified_at, "
    "reviewed_digest";

AnomalyRecord ReadAnomalyRow(const sqlite::Statement& s) {
  AnomalyRecord a;
  a.id = s.Int(0);
  a.sequence_id = s.Int(1);
  a.type = s.Text(2);
  a.first = s.Int(3);
  a.last = s.Int(4);
  a.severity = s.Real(5);
  a.value = s.Real(6);
  a.review = ReviewStateFromName(s.Text(7)).value_or(ReviewState::kOpen);
  a.note = s.Text(8);
  a.author = s.Text(9);
  a.created_at = s.Text(10);
  a.modified_at = s.Text(11);
  a.reviewed_digest = s.Text(12);
  return a;
}

// Infinite values are clamped: SQLite stores them, but JSON cannot carry them.
double Clamped(double v) { return std::isinf(v) ? std::copysign(1e300, v) : v; }

Status ValidateAnomalies(const std::vector<AnomalyRecord>& anomalies) {
  for (const AnomalyRecord& a : anomalies) {
    if (a.type.empty()) return Status::Error("an anomaly needs a type");
    if (a.first < 0 || a.last < a.first)
      return Status::Error("anomaly '" + a.type + "' has an invalid frame range " + std::to_string(a.first) + ".." +
                           std::to_string(a.last));
    // Severity and value may be huge (degenerate poses) but not NaN: NaN cannot be sorted or reviewed.
    if (std::isnan(a.severity) || std::isnan(a.value))
      return Status::Error("anomaly '" + a.type + "' at frame " + std::to_string(a.first) + " has a NaN value");
  }
  return Status::Ok();
}

}  // namespace

std::vector<int64_t> ProjectStore::InsertAnomalies(int64_t sequence_id, const std::vector<AnomalyRecord>& anomalies) {
  LoadSequence(sequence_id);
  sqlite::Statement put(db_, "INSERT INTO anomalies (sequence_id, type, first_frame, last_frame, severity, value, "
                             "review, note, author, created_at, modified_at, reviewed_digest) "
                             "VALUES (?,?,?,?,?,?,?,?,?,?,?,?)");
  const std::string now = NowIso8601();
  std::vector<int64_t> ids;
  for (const AnomalyRecord& a : anomalies) {
    put.Reset();
    put.BindInt(1, sequence_id).BindText(2, a.type).BindInt(3, a.first).BindInt(4, a.last);
    put.BindReal(5, Clamped(a.severity)).BindReal(6, Clamped(a.value)).BindText(7, ReviewStateName(a.review));
    put.BindText(8, a.note).BindText(9, a.author.empty() ? author_ : a.author).BindText(10, now).BindText(11, now);
    put.BindText(12, a.reviewed_digest);
    put.Run();
    ids.push_back(sqlite3_last_insert_rowid(db_));
  }
  return ids;
}

StatusOr<std::vector<int64_t>> ProjectStore::AddAnomalies(int64_t sequence_id,
                                                          const std::vector<AnomalyRecord>& anomalies) {
  std::lock_guard lock(mutex_);
  const std::string what = "store anomaly flags";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  if (Status s = ValidateAnomalies(anomalies); !s.ok()) return s.WithContext(what);
  return Guarded(what, [&]() -> StatusOr<std::vector<int64_t>> {
    sqlite::Transaction transaction(db_, &depth_);
    std::vector<int64_t> ids = InsertAnomalies(sequence_id, anomalies);
    Audit("add_anomalies", "sequence " + std::to_string(sequence_id), "null",
          nlohmann::json({{"count", ids.size()}}).dump());
    transaction.Commit();
    return ids;
  });
}

StatusOr<std::vector<int64_t>> ProjectStore::ReplaceAnomalies(int64_t sequence_id,
                                                              const std::vector<AnomalyRecord>& anomalies) {
  std::lock_guard lock(mutex_);
  const std::string what = "store anomaly flags";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  if (Status s = ValidateAnomalies(anomalies); !s.ok()) return s.WithContext(what);
  return Guarded(what, [&]() -> StatusOr<std::vector<int64_t>> {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement del(db_, "DELETE FROM anomalies WHERE sequence_id = ? AND review = 'open'");
    del.BindInt(1, sequence_id);
    del.Run();
    const int64_t removed = sqlite3_changes64(db_);
    std::vector<int64_t> ids = InsertAnomalies(sequence_id, anomalies);
    Audit("replace_anomalies", "sequence " + std::to_string(sequence_id),
          nlohmann::json({{"open_removed", removed}}).dump(), nlohmann::json({{"count", ids.size()}}).dump());
    transaction.Commit();
    return ids;
  });
}

StatusOr<std::vector<AnomalyRecord>> ProjectStore::ListAnomalies(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read anomaly flags", [&]() -> StatusOr<std::vector<AnomalyRecord>> {
    sqlite::Statement get(db_, std::string("SELECT ") + kAnomalyColumns +
                                   " FROM anomalies WHERE sequence_id = ? ORDER BY first_frame, id");
    get.BindInt(1, sequence_id);
    std::vector<AnomalyRecord> out;
    while (get.Step()) out.push_back(ReadAnomalyRow(get));
    return out;
  });
}

StatusOr<std::string> ProjectStore::PoseDigestOf(int64_t sequence_id, int64_t first, int64_t last) const {
  std::lock_guard lock(mutex_);
  auto keyframes = ListKeyframes(sequence_id);
  if (!keyframes.ok()) return keyframes.status();
  std::vector<KeyframeRecord> in_range;
  for (KeyframeRecord& k : *keyframes)
    if (k.frame >= first && k.frame <= last) in_range.push_back(std::move(k));
  auto poses = ReadFramePoses(sequence_id, first, last);
  if (!poses.ok()) return poses.status();
  return PoseDigest(in_range, *poses, first, last);
}

Status ProjectStore::ReviewAnomaly(int64_t anomaly_id, ReviewState state, const std::string& note,
                                   const std::optional<std::string>& reviewed_digest) {
  std::lock_guard lock(mutex_);
  const std::string what = "review anomaly " + std::to_string(anomaly_id);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, std::string("SELECT ") + kAnomalyColumns + " FROM anomalies WHERE id = ?");
    get.BindInt(1, anomaly_id);
    if (!get.Step()) Refuse("the project has no anomaly with id " + std::to_string(anomaly_id));
    AnomalyRecord a = ReadAnomalyRow(get);
    const nlohmann::json before = AnomalyToJson(a);
    a.review = state;
    a.note = note;
    a.author = author_;
    a.modified_at = NowIso8601();
    if (reviewed_digest) {
      a.reviewed_digest = *reviewed_digest;
    } else if (state == ReviewState::kOpen) {
      a.reviewed_digest.clear();
    } else {
      // Read inside this transaction: the digest is of the very poses the stored review goes with.
      StatusOr<std::string> digest = PoseDigestOf(a.sequence_id, a.first, a.last);
      if (!digest.ok()) Refuse(digest.status().message());
      a.reviewed_digest = *digest;
    }
    sqlite::Statement put(db_, "UPDATE anomalies SET review = ?, note = ?, author = ?, modified_at = ?, "
                               "reviewed_digest = ? WHERE id = ?");
    put.BindText(1, ReviewStateName(state)).BindText(2, note).BindText(3, author_).BindText(4, a.modified_at);
    put.BindText(5, a.reviewed_digest).BindInt(6, anomaly_id);
    put.Run();
    Audit("review_anomaly", "anomaly " + std::to_string(anomaly_id), before.dump(), AnomalyToJson(a).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::UpdateAnomaly(const AnomalyRecord& anomaly, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "update anomaly " + std::to_string(anomaly.id);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  if (Status s = ValidateAnomalies({anomaly}); !s.ok()) return s.WithContext(what);
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, std::string("SELECT ") + kAnomalyColumns + " FROM anomalies WHERE id = ?");
    get.BindInt(1, anomaly.id);
    if (!get.Step()) Refuse("the project has no anomaly with id " + std::to_string(anomaly.id));
    const AnomalyRecord old = ReadAnomalyRow(get);
    AnomalyRecord a = anomaly;
    a.sequence_id = old.sequence_id;
    a.created_at = old.created_at;
    a.modified_at = NowIso8601();
    if (a.author.empty()) a.author = author_;
    sqlite::Statement put(db_, "UPDATE anomalies SET type = ?, first_frame = ?, last_frame = ?, severity = ?, "
                               "value = ?, review = ?, note = ?, author = ?, modified_at = ?, reviewed_digest = ? "
                               "WHERE id = ?");
    put.BindText(1, a.type).BindInt(2, a.first).BindInt(3, a.last).BindReal(4, Clamped(a.severity));
    put.BindReal(5, Clamped(a.value)).BindText(6, ReviewStateName(a.review)).BindText(7, a.note);
    put.BindText(8, a.author).BindText(9, a.modified_at).BindText(10, a.reviewed_digest).BindInt(11, a.id);
    put.Run();
    Audit(action, "anomaly " + std::to_string(a.id), AnomalyToJson(old).dump(), AnomalyToJson(a).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

}  // namespace twinlabel
