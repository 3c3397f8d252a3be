// ProjectStore: keyframes and per-frame poses.
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "labelling/project_store.h"
#include "labelling/record_json.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

constexpr const char* kKeyframeColumns =
    "sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, source, author, created_at, modified_at, note, phase";

std::string Target(int64_t sequence_id, int64_t frame) {
  return "sequence " + std::to_string(sequence_id) + " frame " + std::to_string(frame);
}

// Poses were validated on the way in, so they are assigned without re-normalising.
Rigid3 ReadPose(const sqlite::Statement& s, int col) {
  Rigid3 p;
  p.rotation = Eigen::Quaterniond(s.RealNotNull(col), s.RealNotNull(col + 1), s.RealNotNull(col + 2),
                                  s.RealNotNull(col + 3));
  p.translation = Eigen::Vector3d(s.RealNotNull(col + 4), s.RealNotNull(col + 5), s.RealNotNull(col + 6));
  return p;
}

void BindPose(sqlite::Statement& s, int index, const Rigid3& p) {
  s.BindReal(index, p.rotation.w()).BindReal(index + 1, p.rotation.x()).BindReal(index + 2, p.rotation.y());
  s.BindReal(index + 3, p.rotation.z()).BindReal(index + 4, p.translation.x());
  s.BindReal(index + 5, p.translation.y()).BindReal(index + 6, p.translation.z());
}

KeyframeRecord ReadKeyframeRow(const sqlite::Statement& s) {
  KeyframeRecord k;
  k.sequence_id = s.Int(0);
  k.frame = s.Int(1);
  k.cam_from_twin = ReadPose(s, 2);
  k.source = static_cast<PoseSource>(s.Int(9));
  k.author = s.Text(10);
  k.created_at = s.Text(11);
  k.modified_at = s.Text(12);
  k.note = s.Text(13);
  k.phase = SurgicalPhaseFromName(s.Text(14)).value_or(SurgicalPhase::kNone);
  return k;
}

bool ValidSource(PoseSource source) {
  return static_cast<int>(source) >= 0 && static_cast<int>(source) < kNumPoseSources;
}

// Error text for a frame outside the sequence, or empty when the frame is fine.
std::string FrameProblem(const SequenceRecord& seq, int64_t frame) {
  if (frame < 0) return "frame " + std::to_string(frame) + " is negative";
  if (seq.frame_count > 0 && frame >= seq.frame_count)
    return "frame " + std::to_string(frame) + " is beyond the end of sequence '" + seq.name + "' (" +
           std::to_string(seq.frame_count) + " frames)";
  return {};
}

std::optional<KeyframeRecord> SelectKeyframe(sqlite3* db, int64_t sequence_id, int64_t frame) {
  sqlite::Statement get(db, std::string("SELECT ") + kKeyframeColumns +
                                " FROM keyframes WHERE sequence_id = ? AND frame = ?");
  get.BindInt(1, sequence_id).BindInt(2, frame);
  if (!get.Step()) return std::nullopt;
  return ReadKeyframeRow(get);
}

void InsertKeyframe(sqlite::Statement& put, const KeyframeRecord& k) {
  put.Reset();
  put.BindInt(1, k.sequence_id).BindInt(2, k.frame);
  BindPose(put, 3, k.cam_from_twin);
  put.BindInt(10, static_cast<int>(k.source)).BindText(11, k.author).BindText(12, k.created_at);
  put.BindText(13, k.modified_at).BindText(14, k.note).BindText(15, SurgicalPhaseName(k.phase));
  put.Run();
}

constexpr const char* kInsertKeyframe =
    "INSERT OR REPLACE INTO keyframes (sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, source, author, created_at, "
    "modified_at, note, phase) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)";

}  // namespace

StatusOr<std::optional<KeyframeRecord>> ProjectStore::GetKeyframe(int64_t sequence_id, int64_t frame) const {
  std::lock_guard lock(mutex_);
  return Guarded("read keyframe", [&]() -> StatusOr<std::optional<KeyframeRecord>> {
    return SelectKeyframe(db_, sequence_id, frame);
  });
}

StatusOr<std::vector<KeyframeRecord>> ProjectStore::ListKeyframes(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read keyframes", [&]() -> StatusOr<std::vector<KeyframeRecord>> {
    sqlite::Statement get(db_, std::string("SELECT ") + kKeyframeColumns +
                                   " FROM keyframes WHERE sequence_id = ? ORDER BY frame");
    get.BindInt(1, sequence_id);
    std::vector<KeyframeRecord> out;
    while (get.Step()) out.push_back(ReadKeyframeRow(get));
    return out;
  });
}

Status ProjectStore::PutKeyframe(const KeyframeRecord& keyframe, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "save keyframe " + std::to_string(keyframe.frame);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  if (!keyframe.cam_from_twin.IsValid())
    return Status::Error(what + ": the pose has NaN/inf values or a non-unit rotation; nothing was written");
  if (!ValidSource(keyframe.source)) return Status::Error(what + ": unknown pose source");
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(keyframe.sequence_id);
    if (std::string problem = FrameProblem(seq, keyframe.frame); !problem.empty()) Refuse(problem);
    const std::optional<KeyframeRecord> before = SelectKeyframe(db_, keyframe.sequence_id, keyframe.frame);
    KeyframeRecord stored = keyframe;
    if (stored.author.empty()) stored.author = author_;
    stored.modified_at = NowIso8601();
    if (stored.created_at.empty()) stored.created_at = before ? before->created_at : stored.modified_at;
    sqlite::Statement put(db_, kInsertKeyframe);
    InsertKeyframe(put, stored);
    Audit(action, Target(stored.sequence_id, stored.frame), before ? KeyframeToJson(*before).dump() : "null",
          KeyframeToJson(stored).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::DeleteKeyframe(int64_t sequence_id, int64_t frame, const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "remove keyframe " + std::to_string(frame);
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const std::optional<KeyframeRecord> before = SelectKeyframe(db_, sequence_id, frame);
    if (!before) return Status::Ok();
    sqlite::Statement del(db_, "DELETE FROM keyframes WHERE sequence_id = ? AND frame = ?");
    del.BindInt(1, sequence_id).BindInt(2, frame);
    del.Run();
    Audit(action, Target(sequence_id, frame), KeyframeToJson(*before).dump(), "null");
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<int64_t> ProjectStore::ImportKeyframes(int64_t sequence_id, const std::vector<KeyframeRecord>& keyframes,
                                                const std::string& origin) {
  std::lock_guard lock(mutex_);
  const std::string what = "import keyframes";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  for (const KeyframeRecord& k : keyframes) {
    if (!k.cam_from_twin.IsValid())
      return Status::Error(what + ": frame " + std::to_string(k.frame) +
                           " has a NaN/inf pose or a non-unit rotation; nothing was imported");
    if (!ValidSource(k.source)) return Status::Error(what + ": frame " + std::to_string(k.frame) + ": unknown source");
  }
  return Guarded(what, [&]() -> StatusOr<int64_t> {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(sequence_id);
    for (const KeyframeRecord& k : keyframes)
      if (std::string problem = FrameProblem(seq, k.frame); !problem.empty()) Refuse(problem + "; nothing was imported");
    sqlite::Statement exists(db_, "SELECT created_at FROM keyframes WHERE sequence_id = ? AND frame = ?");
    sqlite::Statement put(db_, kInsertKeyframe);
    const std::string now = NowIso8601();
    nlohmann::json replaced = nlohmann::json::array();
    nlohmann::json frames = nlohmann::json::array();
    for (KeyframeRecord k : keyframes) {
      k.sequence_id = sequence_id;
      if (k.author.empty()) k.author = author_;
      exists.Reset();
      exists.BindInt(1, sequence_id).BindInt(2, k.frame);
      const bool existed = exists.Step();
      if (k.created_at.empty()) k.created_at = existed ? exists.Text(0) : now;
      k.modified_at = now;
      if (existed) replaced.push_back(k.frame);
      frames.push_back(k.frame);
      InsertKeyframe(put, k);
    }
    const nlohmann::json before = {{"replaced_frames", replaced}};
    const nlohmann::json after = {{"origin", origin}, {"count", keyframes.size()}, {"frames", frames}};
    Audit("import_keyframes", "sequence " + std::to_string(sequence_id), before.dump(), after.dump());
    transaction.Commit();
    return static_cast<int64_t>(replaced.size());
  });
}

Status ProjectStore::WriteFramePoses(int64_t sequence_id, const std::vector<FramePose>& poses,
                                     const std::string& action) {
  std::lock_guard lock(mutex_);
  const std::string what = "write " + std::to_string(poses.size()) + " frame poses";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  for (const FramePose& p : poses) {
    if (!p.cam_from_twin.IsValid())
      return Status::Error(what + ": frame " + std::to_string(p.frame) +
                           " has a NaN/inf pose or a non-unit rotation; nothing was written");
    if (!ValidSource(p.source)) return Status::Error(what + ": frame " + std::to_string(p.frame) + ": unknown source");
  }
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(sequence_id);
    sqlite::Statement put(db_,
                          "INSERT OR REPLACE INTO frame_poses (sequence_id, frame, qw, qx, qy, qz, tx, ty, tz, source, "
                          "inliers, inlier_ratio, reprojection_px, visible_fraction, confidence, disagreement_mm, "
                          "reacquired) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    std::vector<int64_t> by_source(kNumPoseSources, 0);
    int64_t first = std::numeric_limits<int64_t>::max(), last = -1;
    for (const FramePose& p : poses) {
      if (std::string problem = FrameProblem(seq, p.frame); !problem.empty()) Refuse(problem + "; nothing was written");
      put.Reset();
      put.BindInt(1, sequence_id).BindInt(2, p.frame);
      BindPose(put, 3, p.cam_from_twin);
      put.BindInt(10, static_cast<int>(p.source));
      if (p.quality.inliers >= 0) put.BindInt(11, p.quality.inliers); else put.BindNull(11);
      put.BindReal(12, p.quality.inlier_ratio).BindReal(13, p.quality.reprojection_px);
      put.BindReal(14, p.quality.visible_fraction).BindReal(15, p.quality.confidence);
      put.BindReal(16, p.quality.disagreement_mm).BindInt(17, p.quality.reacquired ? 1 : 0);
      put.Run();
      ++by_source[static_cast<int>(p.source)];
      first = std::min(first, p.frame);
      last = std::max(last, p.frame);
    }
    nlohmann::json counts = nlohmann::json::object();
    for (int i = 0; i < kNumPoseSources; ++i)
      if (by_source[i] > 0) counts[PoseSourceName(static_cast<PoseSource>(i))] = by_source[i];
    nlohmann::json after = {{"count", poses.size()}, {"by_source", counts}};
    if (!poses.empty()) {
      after["first"] = first;
      after["last"] = last;
    }
    Audit(action, "sequence " + std::to_string(sequence_id), "null", after.dump());
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::vector<FramePose>> ProjectStore::ReadFramePoses(int64_t sequence_id, int64_t first,
                                                              int64_t last) const {
  std::lock_guard lock(mutex_);
  return Guarded("read frame poses", [&]() -> StatusOr<std::vector<FramePose>> {
    sqlite::Statement get(db_, "SELECT frame, qw, qx, qy, qz, tx, ty, tz, source, inliers, inlier_ratio, "
                               "reprojection_px, visible_fraction, confidence, disagreement_mm, reacquired FROM frame_poses "
                               "WHERE sequence_id = ? AND frame BETWEEN ? AND ? ORDER BY frame");
    get.BindInt(1, sequence_id).BindInt(2, first).BindInt(3, last);
    std::vector<FramePose> out;
    sqlite::Statement size(db_, "SELECT frame_count FROM sequences WHERE id = ?");
    size.BindInt(1, sequence_id);
    if (size.Step() && size.Int(0) > 0 && last >= first) {
      // Unsigned: last - first + 1 overflows int64 for the default range. Capped: frame_count comes from the file.
      const uint64_t span = static_cast<uint64_t>(last) - static_cast<uint64_t>(first) + 1;
      const uint64_t wanted = std::min<uint64_t>(static_cast<uint64_t>(size.Int(0)), span);
      out.reserve(static_cast<size_t>(std::min<uint64_t>(wanted, uint64_t(1) << 22)));
    }
    while (get.Step()) {
      FramePose& p = out.emplace_back();
      p.frame = get.Int(0);
      p.cam_from_twin = ReadPose(get, 1);
      p.source = static_cast<PoseSource>(get.Int(8));
      p.quality.inliers = get.IsNull(9) ? -1 : get.Int(9);
      p.quality.inlier_ratio = get.Real(10);
      p.quality.reprojection_px = get.Real(11);
      p.quality.visible_fraction = get.Real(12);
      p.quality.confidence = get.Real(13);
      p.quality.disagreement_mm = get.Real(14);
      p.quality.reacquired = get.Int(15) != 0;
    }
    return out;
  });
}

StatusOr<std::optional<FramePose>> ProjectStore::ReadFramePose(int64_t sequence_id, int64_t frame) const {
  StatusOr<std::vector<FramePose>> poses = ReadFramePoses(sequence_id, frame, frame);
  if (!poses.ok()) return poses.status();
  if (poses->empty()) return std::optional<FramePose>();
  return std::optional<FramePose>(poses->front());
}

StatusOr<int64_t> ProjectStore::DeleteFramePoses(int64_t sequence_id, int64_t first, int64_t last,
                                                 std::optional<PoseSource> only) {
  std::lock_guard lock(mutex_);
  const std::string what = "delete frame poses";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  return Guarded(what, [&]() -> StatusOr<int64_t> {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement del(db_, only ? "DELETE FROM frame_poses WHERE sequence_id = ? AND frame BETWEEN ? AND ? "
                                      "AND source = ?"
                                    : "DELETE FROM frame_poses WHERE sequence_id = ? AND frame BETWEEN ? AND ?");
    del.BindInt(1, sequence_id).BindInt(2, first).BindInt(3, last);
    if (only) del.BindInt(4, static_cast<int>(*only));
    del.Run();
    const int64_t removed = sqlite3_changes64(db_);
    nlohmann::json before = {{"first", first}, {"last", last}, {"removed", removed}};
    if (only) before["source"] = PoseSourceName(*only);
    Audit("delete_frame_poses", "sequence " + std::to_string(sequence_id), before.dump(), "null");
    transaction.Commit();
    return removed;
  });
}

StatusOr<int64_t> ProjectStore::CountFramePoses(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("count frame poses", [&]() -> StatusOr<int64_t> {
    sqlite::Statement get(db_, "SELECT COUNT(*) FROM frame_poses WHERE sequence_id = ?");
    get.BindInt(1, sequence_id);
    return get.Step() ? get.Int(0) : 0;
  });
}

Status ProjectStore::WriteTrackArrivals(int64_t sequence_id, const std::vector<TrackArrival>& arrivals) {
  std::lock_guard lock(mutex_);
  const std::string what = "write " + std::to_string(arrivals.size()) + " track arrivals";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  for (const TrackArrival& a : arrivals) {
    if (!a.cam_from_twin.IsValid() || !std::isfinite(a.residual_mm))
      return Status::Error(what + ": keyframe " + std::to_string(a.keyframe) + " has a NaN/inf arrival; nothing was written");
    if (a.keyframe == a.from_keyframe)
      return Status::Error(what + ": keyframe " + std::to_string(a.keyframe) + " cannot arrive from itself");
  }
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(sequence_id);
    sqlite::Statement put(db_, "INSERT OR REPLACE INTO track_arrivals (sequence_id, keyframe, from_keyframe, qw, qx, "
                               "qy, qz, tx, ty, tz, residual_mm) VALUES (?,?,?,?,?,?,?,?,?,?,?)");
    for (const TrackArrival& a : arrivals) {
      for (int64_t frame : {a.keyframe, a.from_keyframe})
        if (std::string problem = FrameProblem(seq, frame); !problem.empty()) Refuse(problem + "; nothing was written");
      put.Reset();
      put.BindInt(1, sequence_id).BindInt(2, a.keyframe).BindInt(3, a.from_keyframe);
      BindPose(put, 4, a.cam_from_twin);
      put.BindReal(11, a.residual_mm);
      put.Run();
    }
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::vector<TrackArrival>> ProjectStore::ReadTrackArrivals(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read track arrivals", [&]() -> StatusOr<std::vector<TrackArrival>> {
    sqlite::Statement get(db_, "SELECT keyframe, from_keyframe, qw, qx, qy, qz, tx, ty, tz, residual_mm "
                               "FROM track_arrivals WHERE sequence_id = ? ORDER BY keyframe, from_keyframe");
    get.BindInt(1, sequence_id);
    std::vector<TrackArrival> out;
    while (get.Step()) {
      TrackArrival& a = out.emplace_back();
      a.keyframe = get.Int(0);
      a.from_keyframe = get.Int(1);
      a.cam_from_twin = ReadPose(get, 2);
      a.residual_mm = get.Real(9);
    }
    return out;
  });
}

}  // namespace twinlabel
