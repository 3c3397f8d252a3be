// ProjectStore: contours an expert observed on frames (schema v5).
#include <nlohmann/json.hpp>

#include "labelling/project_store.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

constexpr const char* kContourColumns = "id, sequence_id, frame, structure, points, closed, author, created_at";

std::string Target(int64_t contour_id) { return "contour " + std::to_string(contour_id); }

ObservedContour ReadContourRow(const sqlite::Statement& s) {
  ObservedContour c;
  c.id = s.Int(0);
  c.sequence_id = s.Int(1);
  c.frame = s.Int(2);
  c.structure = s.Text(3);
  nlohmann::json points = nlohmann::json::parse(s.Text(4), nullptr, false);
  StatusOr<std::vector<Eigen::Vector2d>> parsed = PointsFromJson(points);
  if (!parsed.ok())
    throw sqlite::SqliteError(SQLITE_CORRUPT, "contour " + std::to_string(c.id) + ": " + parsed.status().message());
  c.points_px = std::move(*parsed);
  c.closed = s.Int(5) != 0;
  c.author = s.Text(6);
  c.created_at = s.Text(7);
  return c;
}

std::optional<ObservedContour> SelectContour(sqlite3* db, int64_t contour_id) {
  sqlite::Statement get(db, std::string("SELECT ") + kContourColumns + " FROM observed_contours WHERE id = ?");
  get.BindInt(1, contour_id);
  if (!get.Step()) return std::nullopt;
  return ReadContourRow(get);
}

}  // namespace

void ProjectStore::CheckContourFits(const ObservedContour& c) const {
  const SequenceRecord seq = LoadSequence(c.sequence_id);
  if (c.frame < 0) Refuse("frame " + std::to_string(c.frame) + " is negative");
  if (seq.frame_count > 0 && c.frame >= seq.frame_count)
    Refuse("frame " + std::to_string(c.frame) + " is beyond the end of sequence '" + seq.name + "' (" +
           std::to_string(seq.frame_count) + " frames)");
  if (std::string problem = ObservedContourProblem(c, seq.width, seq.height); !problem.empty()) Refuse(problem);
  if (seq.twin_id == 0) return;  // no twin to check the name against
  sqlite::Statement names(db_, "SELECT name FROM twin_structures WHERE twin_id = ? ORDER BY position");
  names.BindInt(1, seq.twin_id);
  std::string known;
  while (names.Step()) {
    const std::string name = names.Text(0);
    if (name == c.structure) return;
    known += (known.empty() ? "" : ", ") + name;
  }
  Refuse("unknown structure '" + c.structure + "' (the twin of sequence '" + seq.name + "' has: " + known + ")");
}

StatusOr<int64_t> ProjectStore::AddObservedContour(const ObservedContour& contour, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "add contour of '" + contour.structure + "' on frame " + std::to_string(contour.frame);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> StatusOr<int64_t> {
    sqlite::Transaction transaction(db_, &depth_);
    CheckContourFits(contour);
    if (contour.id > 0 && SelectContour(db_, contour.id)) Refuse("contour " + std::to_string(contour.id) + " exists");
    ObservedContour stored = contour;
    if (stored.author.empty()) stored.author = author_;
    if (stored.created_at.empty()) stored.created_at = NowIso8601();
    sqlite::Statement put(db_, "INSERT INTO observed_contours (id, sequence_id, frame, structure, points, closed, "
                               "author, created_at) VALUES (?,?,?,?,?,?,?,?)");
    if (stored.id > 0) put.BindInt(1, stored.id); else put.BindNull(1);
    put.BindInt(2, stored.sequence_id).BindInt(3, stored.frame).BindText(4, stored.structure);
    put.BindText(5, PointsToText(stored.points_px)).BindInt(6, stored.closed ? 1 : 0);
    put.BindText(7, stored.author).BindText(8, stored.created_at);
    put.Run();
    stored.id = sqlite3_last_insert_rowid(db_);
    Audit(action, Target(stored.id), "null", ObservedContourToJson(stored).dump());
    transaction.Commit();
    return stored.id;
  });
}

Status ProjectStore::UpdateObservedContour(const ObservedContour& contour, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "edit contour " + std::to_string(contour.id);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const std::optional<ObservedContour> before = SelectContour(db_, contour.id);
    if (!before) Refuse("there is no contour " + std::to_string(contour.id));
    ObservedContour stored = *before;  // sequence, frame, author and created_at stay
    stored.structure = contour.structure;
    stored.points_px = contour.points_px;
    stored.closed = contour.closed;
    CheckContourFits(stored);
    sqlite::Statement put(db_, "UPDATE observed_contours SET structure = ?, points = ?, closed = ? WHERE id = ?");
    put.BindText(1, stored.structure).BindText(2, PointsToText(stored.points_px));
    put.BindInt(3, stored.closed ? 1 : 0).BindInt(4, stored.id);
    put.Run();
    Audit(action, Target(stored.id), ObservedContourToJson(*before).dump(), ObservedContourToJson(stored).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::DeleteObservedContour(int64_t contour_id, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "delete contour " + std::to_string(contour_id);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const std::optional<ObservedContour> before = SelectContour(db_, contour_id);
    if (!before) Refuse("there is no contour " + std::to_string(contour_id));
    sqlite::Statement del(db_, "DELETE FROM observed_contours WHERE id = ?");
    del.BindInt(1, contour_id);
    del.Run();
    Audit(action, Target(contour_id), ObservedContourToJson(*before).dump(), "null");
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::optional<ObservedContour>> ProjectStore::GetObservedContour(int64_t contour_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read contour", [&]() -> StatusOr<std::optional<ObservedContour>> {
    return SelectContour(db_, contour_id);
  });
}

StatusOr<std::vector<ObservedContour>> ProjectStore::ListObservedContours(int64_t sequence_id, int64_t first,
                                                                          int64_t last) const {
  std::lock_guard lock(mutex_);
  return Guarded("read contours", [&]() -> StatusOr<std::vector<ObservedContour>> {
    sqlite::Statement get(db_, std::string("SELECT ") + kContourColumns +
                                   " FROM observed_contours WHERE sequence_id = ? AND frame >= ? AND frame <= ? "
                                   "ORDER BY frame, id");
    get.BindInt(1, sequence_id).BindInt(2, first).BindInt(3, last);
    std::vector<ObservedContour> out;
    while (get.Step()) out.push_back(ReadContourRow(get));
    return out;
  });
}

}  // namespace twinlabel
