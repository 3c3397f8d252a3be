// ProjectStore: sequences and twins.
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "labelling/project_store.h"
#include "labelling/record_json.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace {

using store_internal::Guarded;
using store_internal::Refuse;

constexpr const char* kSequenceColumns =
    "id, name, video_path, calibration_path, COALESCE(twin_id, 0), patient_id, side, fps, frame_count, width, "
    "height, fx, fy, cx, cy, dist, created_at";

SequenceRecord ReadSequenceRow(const sqlite::Statement& s) {
  SequenceRecord r;
  r.id = s.Int(0);
  r.name = s.Text(1);
  r.video_path = s.Text(2);
  r.calibration_path = s.Text(3);
  r.twin_id = s.Int(4);
  r.patient_id = s.Text(5);
  r.side = s.Text(6);
  r.fps = s.Real(7);
  r.frame_count = s.Int(8);
  r.width = static_cast<int>(s.Int(9));
  r.height = static_cast<int>(s.Int(10));
  r.fx = s.Real(11);
  r.fy = s.Real(12);
  r.cx = s.Real(13);
  r.cy = s.Real(14);
  try {
    r.dist = nlohmann::json::parse(s.Text(15)).get<std::vector<double>>();
  } catch (const std::exception&) {
    r.dist.clear();
  }
  r.created_at = s.Text(16);
  return r;
}

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

StatusOr<int64_t> ProjectStore::AddTwin(const TwinRecord& twin) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("add a twin"); !s.ok()) return s;
  if (twin.prototype_from_twin && !twin.prototype_from_twin->IsValid())
    return Status::Error("cannot add twin '" + twin.name + "': prototype_from_twin has NaN/inf values");
  for (const TwinStructureRecord& st : twin.structures)
    if (!st.color.allFinite() || !std::isfinite(st.opacity))
      return Status::Error("cannot add twin '" + twin.name + "': structure '" + st.name + "' has a NaN colour/opacity");
  return Guarded("add twin '" + twin.name + "'", [&]() -> StatusOr<int64_t> {
    sqlite::Transaction transaction(db_, &depth_);
    TwinRecord stored = twin;
    stored.description_path = RelativePath(twin.description_path);
    sqlite::Statement insert(db_, "INSERT INTO twins (name, description_path, has_prototype, proto_qw, proto_qx, "
                                  "proto_qy, proto_qz, proto_tx, proto_ty, proto_tz) VALUES (?,?,?,?,?,?,?,?,?,?)");
    insert.BindText(1, stored.name).BindText(2, stored.description_path);
    insert.BindInt(3, stored.prototype_from_twin ? 1 : 0);
    if (stored.prototype_from_twin) {
      const Rigid3& p = *stored.prototype_from_twin;
      insert.BindReal(4, p.rotation.w()).BindReal(5, p.rotation.x()).BindReal(6, p.rotation.y());
      insert.BindReal(7, p.rotation.z()).BindReal(8, p.translation.x()).BindReal(9, p.translation.y());
      insert.BindReal(10, p.translation.z());
    } else {
      for (int i = 4; i <= 10; ++i) insert.BindNull(i);
    }
    insert.Run();
    stored.id = sqlite3_last_insert_rowid(db_);
    sqlite::Statement part(db_, "INSERT INTO twin_structures (twin_id, position, name, role, file, color_r, color_g, "
                                "color_b, opacity, visible) VALUES (?,?,?,?,?,?,?,?,?,?)");
    for (size_t i = 0; i < stored.structures.size(); ++i) {
      const TwinStructureRecord& st = stored.structures[i];
      part.Reset();
      part.BindInt(1, stored.id).BindInt(2, static_cast<int64_t>(i)).BindText(3, st.name).BindText(4, RoleName(st.role));
      part.BindText(5, st.file).BindReal(6, st.color.x()).BindReal(7, st.color.y()).BindReal(8, st.color.z());
      part.BindReal(9, st.opacity).BindInt(10, st.visible ? 1 : 0);
      part.Run();
    }
    Audit("add_twin", "twin " + std::to_string(stored.id), "null", TwinToJson(stored).dump());
    transaction.Commit();
    return stored.id;
  });
}

StatusOr<std::vector<TwinRecord>> ProjectStore::ListTwins() const {
  std::lock_guard lock(mutex_);
  return Guarded("read twins", [&]() -> StatusOr<std::vector<TwinRecord>> {
    std::vector<TwinRecord> out;
    sqlite::Statement get(db_, "SELECT id, name, description_path, has_prototype, proto_qw, proto_qx, proto_qy, "
                               "proto_qz, proto_tx, proto_ty, proto_tz FROM twins ORDER BY id");
    while (get.Step()) {
      TwinRecord t;
      t.id = get.Int(0);
      t.name = get.Text(1);
      t.description_path = get.Text(2);
      if (get.Int(3) != 0) {
        Rigid3 p;
        p.rotation = Eigen::Quaterniond(get.Real(4), get.Real(5), get.Real(6), get.Real(7));
        p.translation = Eigen::Vector3d(get.Real(8), get.Real(9), get.Real(10));
        if (p.IsValid()) t.prototype_from_twin = p;
      }
      out.push_back(std::move(t));
    }
    sqlite::Statement parts(db_, "SELECT name, role, file, color_r, color_g, color_b, opacity, visible "
                                 "FROM twin_structures WHERE twin_id = ? ORDER BY position");
    for (TwinRecord& t : out) {
      parts.Reset();
      parts.BindInt(1, t.id);
      while (parts.Step()) {
        TwinStructureRecord st;
        st.name = parts.Text(0);
        st.role = RoleFromName(parts.Text(1));
        st.file = parts.Text(2);
        st.color = Eigen::Vector3f(static_cast<float>(parts.Real(3)), static_cast<float>(parts.Real(4)),
                                   static_cast<float>(parts.Real(5)));
        st.opacity = static_cast<float>(parts.Real(6));
        st.visible = parts.Int(7) != 0;
        t.structures.push_back(std::move(st));
      }
    }
    return out;
  });
}

StatusOr<TwinRecord> ProjectStore::GetTwin(int64_t twin_id) const {
  StatusOr<std::vector<TwinRecord>> twins = ListTwins();
  if (!twins.ok()) return twins.status();
  for (const TwinRecord& t : *twins)
    if (t.id == twin_id) return t;
  return Status::Error("the project has no twin with id " + std::to_string(twin_id));
}

Status ProjectStore::SetStructureDisplay(int64_t twin_id, int index, const Eigen::Vector3f& color, float opacity,
                                         bool visible) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("change the twin display"); !s.ok()) return s;
  if (!color.allFinite() || !std::isfinite(opacity)) return Status::Error("colour and opacity must be finite");
  return Guarded("change the twin display", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, "SELECT color_r, color_g, color_b, opacity, visible FROM twin_structures "
                               "WHERE twin_id = ? AND position = ?");
    get.BindInt(1, twin_id).BindInt(2, index);
    if (!get.Step()) Refuse("twin " + std::to_string(twin_id) + " has no structure " + std::to_string(index));
    const nlohmann::json before = {{"color", {get.Real(0), get.Real(1), get.Real(2)}},
                                   {"opacity", get.Real(3)},
                                   {"visible", get.Int(4) != 0}};
    sqlite::Statement put(db_, "UPDATE twin_structures SET color_r = ?, color_g = ?, color_b = ?, opacity = ?, "
                               "visible = ? WHERE twin_id = ? AND position = ?");
    put.BindReal(1, color.x()).BindReal(2, color.y()).BindReal(3, color.z()).BindReal(4, opacity);
    put.BindInt(5, visible ? 1 : 0).BindInt(6, twin_id).BindInt(7, index);
    put.Run();
    const nlohmann::json after = {{"color", {color.x(), color.y(), color.z()}}, {"opacity", opacity},
                                  {"visible", visible}};
    Audit("set_structure_display", "twin " + std::to_string(twin_id) + " structure " + std::to_string(index),
          before.dump(), after.dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::SetTwinPrototype(int64_t twin_id, const std::optional<Rigid3>& prototype_from_twin) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("store the twin's prototype registration"); !s.ok()) return s;
  if (prototype_from_twin && !prototype_from_twin->IsValid())
    return Status::Error("prototype_from_twin has NaN/inf values or a non-unit rotation");
  return Guarded("store the twin's prototype registration", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, "SELECT has_prototype, proto_qw, proto_qx, proto_qy, proto_qz, proto_tx, proto_ty, "
                               "proto_tz FROM twins WHERE id = ?");
    get.BindInt(1, twin_id);
    if (!get.Step()) Refuse("the project has no twin " + std::to_string(twin_id));
    auto json_of = [](const std::optional<Rigid3>& p) -> nlohmann::json {
      if (!p) return nullptr;
      return {{"q", {p->rotation.w(), p->rotation.x(), p->rotation.y(), p->rotation.z()}},
              {"t", {p->translation.x(), p->translation.y(), p->translation.z()}}};
    };
    std::optional<Rigid3> before;
    if (get.Int(0) != 0) {
      before = Rigid3(Eigen::Quaterniond(get.Real(1), get.Real(2), get.Real(3), get.Real(4)),
                      Eigen::Vector3d(get.Real(5), get.Real(6), get.Real(7)));
    }
    sqlite::Statement put(db_, "UPDATE twins SET has_prototype = ?, proto_qw = ?, proto_qx = ?, proto_qy = ?, "
                               "proto_qz = ?, proto_tx = ?, proto_ty = ?, proto_tz = ? WHERE id = ?");
    put.BindInt(1, prototype_from_twin ? 1 : 0);
    if (prototype_from_twin) {
      const Rigid3& p = *prototype_from_twin;
      put.BindReal(2, p.rotation.w()).BindReal(3, p.rotation.x()).BindReal(4, p.rotation.y());
      put.BindReal(5, p.rotation.z()).BindReal(6, p.translation.x()).BindReal(7, p.translation.y());
      put.BindReal(8, p.translation.z());
    } else {
      for (int i = 2; i <= 8; ++i) put.BindNull(i);
    }
    put.BindInt(9, twin_id);
    put.Run();
    Audit("set_twin_prototype", "twin " + std::to_string(twin_id), json_of(before).dump(),
          json_of(prototype_from_twin).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::SetSequenceVideo(int64_t sequence_id, const std::string& video_path) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("relink the sequence's video"); !s.ok()) return s;
  if (video_path.empty()) return Status::Error("a sequence needs a video path");
  return Guarded("relink the sequence's video", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord before = LoadSequence(sequence_id);
    const std::string after = RelativePath(video_path);
    sqlite::Statement put(db_, "UPDATE sequences SET video_path = ? WHERE id = ?");
    put.BindText(1, after).BindInt(2, sequence_id);
    put.Run();
    Audit("relink_sequence_video", "sequence " + std::to_string(sequence_id),
          nlohmann::json{{"video_path", before.video_path}}.dump(), nlohmann::json{{"video_path", after}}.dump());
    transaction.Commit();
    return Status::Ok();
  });
}

Status ProjectStore::SetTwinDescription(int64_t twin_id, const std::string& description_path) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("relink the twin"); !s.ok()) return s;
  if (description_path.empty()) return Status::Error("a twin needs a description path");
  return Guarded("relink the twin", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, "SELECT description_path FROM twins WHERE id = ?");
    get.BindInt(1, twin_id);
    if (!get.Step()) Refuse("the project has no twin " + std::to_string(twin_id));
    const std::string before = get.Text(0);
    const std::string after = RelativePath(description_path);
    sqlite::Statement put(db_, "UPDATE twins SET description_path = ? WHERE id = ?");
    put.BindText(1, after).BindInt(2, twin_id);
    put.Run();
    Audit("relink_twin", "twin " + std::to_string(twin_id), nlohmann::json{{"description_path", before}}.dump(),
          nlohmann::json{{"description_path", after}}.dump());
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<int64_t> ProjectStore::AddSequence(const SequenceRecord& sequence) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("add a sequence"); !s.ok()) return s;
  if (sequence.video_path.empty()) return Status::Error("a sequence needs a video path");
  if (sequence.side != "" && sequence.side != "left" && sequence.side != "right")
    return Status::Error("side must be 'left' or 'right', not '" + sequence.side + "'");
  if (!Finite(sequence.fps) || sequence.fps < 0 || sequence.frame_count < 0 || sequence.width < 0 ||
      sequence.height < 0 || !Finite(sequence.fx) || !Finite(sequence.fy) || !Finite(sequence.cx) ||
      !Finite(sequence.cy))
    return Status::Error("sequence has a negative or non-finite fps, size, frame count or intrinsic");
  for (double d : sequence.dist)
    if (!Finite(d)) return Status::Error("sequence distortion has NaN/inf values");
  return Guarded("add sequence", [&]() -> StatusOr<int64_t> {
    sqlite::Transaction transaction(db_, &depth_);
    SequenceRecord stored = sequence;
    stored.video_path = RelativePath(sequence.video_path);
    stored.calibration_path = RelativePath(sequence.calibration_path);
    stored.created_at = NowIso8601();
    std::set<std::string> names;
    sqlite::Statement all(db_, "SELECT name FROM sequences");
    while (all.Step()) names.insert(all.Text(0));
    if (!stored.name.empty()) {
      if (names.count(stored.name)) Refuse("the project already has a sequence named '" + stored.name + "'");
    } else {
      const std::string stem = std::filesystem::path(sequence.video_path).stem().string();
      const std::string base = stem.empty() ? "sequence" : stem;
      stored.name = base;
      for (int i = 2; names.count(stored.name); ++i) stored.name = base + "_" + std::to_string(i);
    }
    if (stored.twin_id != 0) {
      sqlite::Statement twin(db_, "SELECT 1 FROM twins WHERE id = ?");
      twin.BindInt(1, stored.twin_id);
      if (!twin.Step()) Refuse("the project has no twin with id " + std::to_string(stored.twin_id));
    }
    sqlite::Statement insert(db_, "INSERT INTO sequences (name, video_path, calibration_path, twin_id, patient_id, "
                                  "side, fps, frame_count, width, height, fx, fy, cx, cy, dist, created_at) "
                                  "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    insert.BindText(1, stored.name).BindText(2, stored.video_path).BindText(3, stored.calibration_path);
    if (stored.twin_id != 0) insert.BindInt(4, stored.twin_id); else insert.BindNull(4);
    insert.BindText(5, stored.patient_id).BindText(6, stored.side).BindReal(7, stored.fps);
    insert.BindInt(8, stored.frame_count).BindInt(9, stored.width).BindInt(10, stored.height);
    insert.BindReal(11, stored.fx).BindReal(12, stored.fy).BindReal(13, stored.cx).BindReal(14, stored.cy);
    insert.BindText(15, nlohmann::json(stored.dist).dump()).BindText(16, stored.created_at);
    insert.Run();
    stored.id = sqlite3_last_insert_rowid(db_);
    Audit("add_sequence", "sequence " + std::to_string(stored.id), "null", SequenceToJson(stored).dump());
    transaction.Commit();
    return stored.id;
  });
}

Status ProjectStore::SetSequenceCalibration(int64_t sequence_id, const std::string& calibration_path, double fx,
                                            double fy, double cx, double cy, const std::vector<double>& dist) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("change the sequence's calibration"); !s.ok()) return s;
  if (!Finite(fx) || !Finite(fy) || !Finite(cx) || !Finite(cy) || fx <= 0 || fy <= 0)
    return Status::Error("the calibration needs positive, finite focal lengths and a finite principal point");
  for (double d : dist)
    if (!Finite(d)) return Status::Error("the calibration's distortion has NaN/inf values");
  return Guarded("change the sequence's calibration", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord before = LoadSequence(sequence_id);
    SequenceRecord after = before;
    after.calibration_path = calibration_path.empty() ? std::string() : RelativePath(calibration_path);
    after.fx = fx;
    after.fy = fy;
    after.cx = cx;
    after.cy = cy;
    after.dist = dist;
    sqlite::Statement put(db_, "UPDATE sequences SET calibration_path = ?, fx = ?, fy = ?, cx = ?, cy = ?, dist = ? "
                               "WHERE id = ?");
    put.BindText(1, after.calibration_path).BindReal(2, fx).BindReal(3, fy).BindReal(4, cx).BindReal(5, cy);
    put.BindText(6, nlohmann::json(dist).dump()).BindInt(7, sequence_id);
    put.Run();
    auto camera_json = [](const SequenceRecord& r) {
      return nlohmann::json{{"calibration_path", r.calibration_path}, {"fx", r.fx}, {"fy", r.fy},
                            {"cx", r.cx},  {"cy", r.cy}, {"dist", r.dist}};
    };
    Audit("set_sequence_calibration", "sequence " + std::to_string(sequence_id), camera_json(before).dump(),
          camera_json(after).dump());
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::vector<SequenceRecord>> ProjectStore::ListSequences() const {
  std::lock_guard lock(mutex_);
  return Guarded("read sequences", [&]() -> StatusOr<std::vector<SequenceRecord>> {
    std::vector<SequenceRecord> out;
    sqlite::Statement get(db_, std::string("SELECT ") + kSequenceColumns + " FROM sequences ORDER BY id");
    while (get.Step()) out.push_back(ReadSequenceRow(get));
    return out;
  });
}

SequenceRecord ProjectStore::LoadSequence(int64_t sequence_id) const {
  sqlite::Statement get(db_, std::string("SELECT ") + kSequenceColumns + " FROM sequences WHERE id = ?");
  get.BindInt(1, sequence_id);
  if (!get.Step()) Refuse("the project has no sequence with id " + std::to_string(sequence_id));
  return ReadSequenceRow(get);
}

StatusOr<SequenceRecord> ProjectStore::GetSequence(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read sequence", [&]() -> StatusOr<SequenceRecord> { return LoadSequence(sequence_id); });
}

StatusOr<SequenceRecord> ProjectStore::FindSequence(const std::string& selector) const {
  StatusOr<std::vector<SequenceRecord>> all = ListSequences();
  if (!all.ok()) return all.status();
  std::string names;
  for (const SequenceRecord& s : *all) names += (names.empty() ? "" : ", ") + s.name;
  if (selector.empty()) {
    if (all->size() == 1) return all->front();
    if (all->empty()) return Status::Error("the project has no sequence yet (add one with `twinlabel new`)");
    return Status::Error("the project has " + std::to_string(all->size()) +
                         " sequences; choose one with --sequence (" + names + ")");
  }
  for (const SequenceRecord& s : *all)
    if (s.name == selector) return s;
  for (const SequenceRecord& s : *all)
    if (std::to_string(s.id) == selector) return s;
  return Status::Error("no sequence '" + selector + "' in the project (sequences: " + (names.empty() ? "none" : names) +
                       ")");
}

StatusOr<std::vector<SequenceRecord>> ProjectStore::SelectSequences(const std::string& selector) const {
  if (selector.empty()) return ListSequences();
  StatusOr<SequenceRecord> one = FindSequence(selector);
  if (!one.ok()) return one.status();
  return std::vector<SequenceRecord>{*one};
}

Status ProjectStore::SetSequenceStereo(const SequenceStereoRecord& stereo) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("set the stereo view of a sequence"); !s.ok()) return s;
  if (stereo.layout != "two-files")
    return Status::Error("stereo layout '" + stereo.layout +
                         "' cannot be stored in a project yet (only two-files: a right video beside the left one)");
  if (stereo.right_video_path.empty()) return Status::Error("a stereo sequence needs a right video");
  return Guarded("set stereo view", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    const SequenceRecord seq = LoadSequence(stereo.sequence_id);
    SequenceStereoRecord stored = stereo;
    stored.right_video_path = RelativePath(stereo.right_video_path);
    stored.calibration_path = stereo.calibration_path.empty() ? "" : RelativePath(stereo.calibration_path);
    nlohmann::json before = nullptr;
    sqlite::Statement get(db_, "SELECT layout, right_video_path, calibration_path FROM sequence_stereo "
                               "WHERE sequence_id = ?");
    get.BindInt(1, seq.id);
    if (get.Step())
      before = {{"layout", get.Text(0)}, {"right_video_path", get.Text(1)}, {"calibration_path", get.Text(2)}};
    sqlite::Statement put(db_, "INSERT OR REPLACE INTO sequence_stereo (sequence_id, layout, right_video_path, "
                               "calibration_path) VALUES (?,?,?,?)");
    put.BindInt(1, seq.id).BindText(2, stored.layout).BindText(3, stored.right_video_path);
    put.BindText(4, stored.calibration_path);
    put.Run();
    const nlohmann::json after = {{"layout", stored.layout},
                                  {"right_video_path", stored.right_video_path},
                                  {"calibration_path", stored.calibration_path}};
    Audit("set_sequence_stereo", "sequence " + std::to_string(seq.id), before.dump(), after.dump());
    transaction.Commit();
    return Status::Ok();
  });
}

StatusOr<std::optional<SequenceStereoRecord>> ProjectStore::GetSequenceStereo(int64_t sequence_id) const {
  std::lock_guard lock(mutex_);
  return Guarded("read stereo view", [&]() -> StatusOr<std::optional<SequenceStereoRecord>> {
    sqlite::Statement get(db_, "SELECT layout, right_video_path, calibration_path FROM sequence_stereo "
                               "WHERE sequence_id = ?");
    get.BindInt(1, sequence_id);
    if (!get.Step()) return std::optional<SequenceStereoRecord>();
    SequenceStereoRecord r;
    r.sequence_id = sequence_id;
    r.layout = get.Text(0);
    r.right_video_path = get.Text(1);
    r.calibration_path = get.Text(2);
    return std::optional<SequenceStereoRecord>(r);
  });
}

}  // namespace twinlabel
