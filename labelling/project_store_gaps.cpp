// ProjectStore: spans that tracking gave no pose (tracking gaps, schema v4).
#include <nlohmann/json.hpp>

#include "labelling/project_store.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

}  // namespace

Status ProjectStore::ReplaceTrackGaps(int64_t sequence_id, int64_t first, int64_t last,
                                      const std::vector<TrackGap>& gaps) {
  std::lock_guard lock(mutex_);
  const std::string what = "write " + std::to_string(gaps.size()) + " tracking gaps";
  if (Status s = CheckWritable(what); !s.ok()) return s;
  if (last < first) return Status::Error(what + ": empty frame range");
  for (const TrackGap& g : gaps) {
    if (g.first < first || g.last > last || g.last < g.first)
      return Status::Error(what + ": gap " + std::to_string(g.first) + ".." + std::to_string(g.last) +
                           " is not inside " + std::to_string(first) + ".." + std::to_string(last));
    if (g.reason.empty()) return Status::Error(what + ": a gap needs a reason");
  }
  return Guarded(what, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(sequence_id);
    for (const TrackGap& g : gaps)
      if (seq.frame_count > 0 && g.last >= seq.frame_count)
        Refuse("gap " + std::to_string(g.first) + ".." + std::to_string(g.last) + " is beyond the end of sequence '" +
               seq.name + "'; nothing was written");
    sqlite::Statement del(db_, "DELETE FROM track_gaps WHERE sequence_id = ? AND last_frame >= ? AND first_frame <= ?");
    del.BindInt(1, sequence_id).BindInt(2, first).BindInt(3, last);
    del.Run();
    const int64_t removed = sqlite3_changes64(db_);
    sqlite::Statement put(db_, "INSERT OR REPLACE INTO track_gaps (sequence_id, first_frame, last_frame, reason) "
                               "VALUES (?,?,?,?)");
    int64_t frames = 0;
    for (const TrackGap& g : gaps) {
      put.Reset();
      put.BindInt(1, sequence_id).BindInt(2, g.first).BindInt(3, g.last).BindText(4, g.reason);
      put.Run();
      frames += g.last - g.first + 1;
    }
    if (removed > 0 || !gaps.empty()) {
      const nlohmann::json before = {{"first", first}, {"last", last}, {"removed", removed}};
      const nlohmann::json after = {{"count", gaps.size()}, {"frames", frames}};
      Audit("write_track_gaps", "sequence " + std::to_string(sequence_id), before.dump(), after.dump());
    }
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::vector<TrackGap>> ProjectStore::ReadTrackGaps(int64_t sequence_id, int64_t first, int64_t last) const {
  std::lock_guard lock(mutex_);
  return Guarded("read tracking gaps", [&]() -> StatusOr<std::vector<TrackGap>> {
    sqlite::Statement get(db_, "SELECT first_frame, last_frame, reason FROM track_gaps WHERE sequence_id = ? AND "
                               "last_frame >= ? AND first_frame <= ? ORDER BY first_frame");
    get.BindInt(1, sequence_id).BindInt(2, first).BindInt(3, last);
    std::vector<TrackGap> out;
    while (get.Step()) out.push_back(TrackGap{get.Int(0), get.Int(1), get.Text(2)});
    return out;
  });
}

}  // namespace twinlabel
