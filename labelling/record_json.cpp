#include "labelling/record_json.h"

#include <cmath>

namespace twinlabel {

nlohmann::json PoseToJson(const Rigid3& pose) {
  const Eigen::Vector3d& t = pose.translation;
  return {{"R", pose.RotationRowMajor()}, {"t", {t.x(), t.y(), t.z()}}};
}

nlohmann::json QualityToJson(const PoseQuality& q) {
  nlohmann::json j = nlohmann::json::object();
  if (q.inliers >= 0) j["inliers"] = q.inliers;
  if (std::isfinite(q.inlier_ratio)) j["inlier_ratio"] = q.inlier_ratio;
  if (std::isfinite(q.reprojection_px)) j["reprojection_px"] = q.reprojection_px;
  if (std::isfinite(q.visible_fraction)) j["visible_fraction"] = q.visible_fraction;
  if (std::isfinite(q.confidence)) j["confidence"] = q.confidence;
  return j;
}

nlohmann::json KeyframeToJson(const KeyframeRecord& k) {
  nlohmann::json j = PoseToJson(k.cam_from_twin);
  j["sequence_id"] = k.sequence_id;
  j["frame"] = k.frame;
  j["source"] = PoseSourceName(k.source);
  j["author"] = k.author;
  j["created_at"] = k.created_at;
  j["modified_at"] = k.modified_at;
  j["note"] = k.note;
  j["phase"] = SurgicalPhaseName(k.phase);
  return j;
}

nlohmann::json FramePoseToJson(const FramePose& p) {
  nlohmann::json j = PoseToJson(p.cam_from_twin);
  j["frame"] = p.frame;
  j["source"] = PoseSourceName(p.source);
  j["quality"] = QualityToJson(p.quality);
  return j;
}

nlohmann::json SequenceToJson(const SequenceRecord& s) {
  return {{"id", s.id},
          {"name", s.name},
          {"video", s.video_path},
          {"calibration", s.calibration_path},
          {"twin_id", s.twin_id},
          {"patient_id", s.patient_id},
          {"side", s.side},
          {"fps", s.fps},
          {"frame_count", s.frame_count},
          {"width", s.width},
          {"height", s.height},
          {"K", {{s.fx, 0.0, s.cx}, {0.0, s.fy, s.cy}, {0.0, 0.0, 1.0}}},
          {"dist", s.dist},
          {"created_at", s.created_at}};
}

nlohmann::json TwinToJson(const TwinRecord& t) {
  nlohmann::json structures = nlohmann::json::array();
  for (const TwinStructureRecord& s : t.structures)
    structures.push_back({{"name", s.name},
                          {"role", RoleName(s.role)},
                          {"file", s.file},
                          {"color", {s.color.x(), s.color.y(), s.color.z()}},
                          {"opacity", s.opacity},
                          {"visible", s.visible}});
  nlohmann::json j = {{"id", t.id}, {"name", t.name}, {"description", t.description_path},
                      {"structures", structures}};
  if (t.prototype_from_twin) j["prototype_from_twin"] = PoseToJson(*t.prototype_from_twin);
  return j;
}

nlohmann::json AnomalyToJson(const AnomalyRecord& a) {
  return {{"id", a.id},         {"sequence_id", a.sequence_id}, {"type", a.type},
          {"first", a.first},   {"last", a.last},               {"severity", a.severity},
          {"value", a.value},   {"review", ReviewStateName(a.review)}, {"note", a.note},
          {"author", a.author}, {"created_at", a.created_at},   {"modified_at", a.modified_at},
          {"reviewed_digest", a.reviewed_digest}};
}

}  // namespace twinlabel
