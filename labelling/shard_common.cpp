#include "labelling/shard_common.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "labelling/record_json.h"

namespace twinlabel {

StatusOr<TrackShardIdentity> ShardIdentityOf(const ProjectStore& store, const SequenceRecord& sequence) {
  StatusOr<std::optional<std::string>> created = store.GetSetting("created_at");
  if (!created.ok()) return created.status();
  TrackShardIdentity id;
  id.project_created_at = created->value_or("");
  id.sequence_id = sequence.id;
  id.sequence_name = sequence.name;
  id.sequence_created_at = sequence.created_at;
  return id;
}

nlohmann::json ShardIdentityJson(const TrackShardIdentity& id, const std::string& project_path) {
  return {{"project", {{"created_at", id.project_created_at}, {"path", project_path}}},
          {"sequence", {{"id", id.sequence_id}, {"name", id.sequence_name}, {"created_at", id.sequence_created_at}}}};
}

TrackShardIdentity ShardIdentityFromJson(const nlohmann::json& header, std::string* project_path) {
  TrackShardIdentity id;
  id.project_created_at = header.at("project").at("created_at").get<std::string>();
  if (project_path) *project_path = header.at("project").value("path", "");
  id.sequence_id = header.at("sequence").at("id").get<int64_t>();
  id.sequence_name = header.at("sequence").at("name").get<std::string>();
  id.sequence_created_at = header.at("sequence").at("created_at").get<std::string>();
  return id;
}

std::string ForeignShardMessage(const ProjectStore& store, const std::string& file, const TrackShardIdentity& id,
                                const std::string& project_path) {
  StatusOr<SequenceRecord> sequence = store.GetSequence(id.sequence_id);
  StatusOr<TrackShardIdentity> here =
      sequence.ok() ? ShardIdentityOf(store, *sequence) : StatusOr<TrackShardIdentity>(sequence.status());
  if (here.ok() && *here == id) return "";
  return "shard file " + file + " was made from another project (" +
         (project_path.empty() ? std::string("") : project_path + ", ") + "sequence '" + id.sequence_name +
         "' created " + id.sequence_created_at + ") than " + store.path() + "; nothing was merged";
}

nlohmann::json QuaternionJson(const Rigid3& p) {
  return {p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z()};
}

Rigid3 ExactPose(const nlohmann::json& q, const nlohmann::json& t) {
  Rigid3 p;
  p.rotation = Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                                  q.at(3).get<double>());
  p.translation = Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>());
  if (!p.IsValid()) throw std::invalid_argument("a pose is not finite or not a unit quaternion");
  return p;
}

nlohmann::json ExactPoseJson(const Rigid3& p) {
  return {{"q", QuaternionJson(p)}, {"t", {p.translation.x(), p.translation.y(), p.translation.z()}}};
}

nlohmann::json FullQualityJson(const PoseQuality& q) {
  nlohmann::json j = QualityToJson(q);
  if (std::isfinite(q.disagreement_mm)) j["disagreement_mm"] = q.disagreement_mm;
  if (q.reacquired) j["reacquired"] = true;
  return j;
}

PoseQuality QualityFromJson(const nlohmann::json& j) {
  PoseQuality q;
  auto real = [&](const char* key, double* out) {
    if (j.contains(key)) *out = j.at(key).get<double>();
  };
  if (j.contains("inliers")) q.inliers = j.at("inliers").get<int64_t>();
  real("inlier_ratio", &q.inlier_ratio);
  real("reprojection_px", &q.reprojection_px);
  real("visible_fraction", &q.visible_fraction);
  real("confidence", &q.confidence);
  real("disagreement_mm", &q.disagreement_mm);
  if (j.contains("reacquired")) q.reacquired = j.at("reacquired").get<bool>();
  return q;
}

bool SameStoredPose(const FramePose& a, const FramePose& b) {
  auto same = [](double u, double v) { return u == v || (std::isnan(u) && std::isnan(v)); };
  return a.frame == b.frame && a.source == b.source &&
         a.cam_from_twin.rotation.coeffs() == b.cam_from_twin.rotation.coeffs() &&
         a.cam_from_twin.translation == b.cam_from_twin.translation && a.quality.inliers == b.quality.inliers &&
         same(a.quality.inlier_ratio, b.quality.inlier_ratio) &&
         same(a.quality.reprojection_px, b.quality.reprojection_px) &&
         same(a.quality.visible_fraction, b.quality.visible_fraction) &&
         same(a.quality.confidence, b.quality.confidence) &&
         same(a.quality.disagreement_mm, b.quality.disagreement_mm) && a.quality.reacquired == b.quality.reacquired;
}

std::string FirstDigestDifference(const std::string& file, const std::string& now) {
  std::istringstream sa(file), sb(now);
  std::string ia, ib;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(sa, ia, ';'));
    const bool more_b = static_cast<bool>(std::getline(sb, ib, ';'));
    if (!more_a && !more_b) return "";
    if (!more_a) ia = "(absent)";
    if (!more_b) ib = "(absent)";
    if (ia != ib) return "file " + ia + ", now " + ib;
  }
}

}  // namespace twinlabel
