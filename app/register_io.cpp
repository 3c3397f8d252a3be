#include "app/register_io.h"

#include <array>
#include <fstream>

#include "app/command.h"
#include "assets/mesh_io.h"

namespace twinlabel::app {

StatusOr<RegistrationCloud> LoadRegistrationCloud(const std::string& path) {
  auto cloud = LoadPointCloud(path);
  if (!cloud.ok()) return cloud.status();
  RegistrationCloud out;
  for (const auto& p : cloud->positions) out.points.push_back(p.cast<double>());
  if (cloud->normals.size() == cloud->positions.size())
    for (const auto& n : cloud->normals) out.normals.push_back(n.cast<double>().normalized());
  return out;
}

StatusOr<Rigid3> ReadPoseJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  try {
    nlohmann::json doc = nlohmann::json::parse(in);
    if (doc.contains("frames") && !doc["frames"].empty()) doc = doc["frames"][0];
    std::array<double, 9> r{};
    for (int i = 0; i < 9; ++i) r[i] = doc.at("R").at(i).get<double>();
    const auto& t = doc.at("t");
    return Rigid3::FromRowMajor(r,
                                Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
  } catch (const std::exception& e) {
    return Status::Error(path + ": expected {\"R\": [9], \"t\": [3]} (" + e.what() + ")");
  }
}

StatusOr<Rigid3> ReadPoseOfFrame(const std::string& path, int64_t frame) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  try {
    const nlohmann::json doc = nlohmann::json::parse(in);
    if (doc.contains("frames") && doc["frames"].is_array()) {
      for (const auto& f : doc["frames"])
        if (f.contains("index") && f["index"].is_number_integer() && f["index"].get<int64_t>() == frame &&
            f.contains("R") && f.contains("t")) {
          std::array<double, 9> r{};
          for (int i = 0; i < 9; ++i) r[static_cast<size_t>(i)] = f.at("R").at(static_cast<size_t>(i)).get<double>();
          const auto& t = f.at("t");
          return Rigid3::FromRowMajor(
              r, Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
        }
    }
  } catch (const std::exception& e) {
    return Status::Error(path + ": not a pose JSON (" + e.what() + ")");
  }
  return ReadPoseJson(path);
}

nlohmann::json PoseJson(const Rigid3& target_from_source) {
  const auto R = target_from_source.RotationRowMajor();
  const Eigen::Vector3d& t = target_from_source.translation;
  return {{"R", std::vector<double>(R.begin(), R.end())}, {"t", {t.x(), t.y(), t.z()}}};
}

int PrintRegistration(const nlohmann::json& doc, bool json) {
  if (json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

StatusOr<std::pair<Rigid3, std::string>> RegistrationStart(const std::string& init, int64_t frame,
                                                           const ProjectStore& store, int64_t sequence_id) {
  if (!init.empty()) {
    auto pose = ReadPoseOfFrame(init, frame);
    if (!pose.ok()) return pose.status();
    return std::make_pair(*pose, std::string("init"));
  }
  auto keyframe = store.GetKeyframe(sequence_id, frame);
  if (!keyframe.ok()) return keyframe.status();
  if (keyframe->has_value()) return std::make_pair((*keyframe)->cam_from_twin, std::string("keyframe"));
  auto stored = store.ReadFramePose(sequence_id, frame);
  if (!stored.ok()) return stored.status();
  if (stored->has_value())
    return std::make_pair((*stored)->cam_from_twin, std::string(PoseSourceName((*stored)->source)));
  return Status::Error("frame " + std::to_string(frame) +
                       " has no keyframe and no stored pose to start from: give one with --init POSE.json");
}

Status WriteRegisteredKeyframe(ProjectStore& store, int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                               const std::string& action) {
  KeyframeRecord k;
  if (auto existing = store.GetKeyframe(sequence_id, frame); existing.ok() && existing->has_value()) k = **existing;
  k.sequence_id = sequence_id;
  k.frame = frame;
  k.cam_from_twin = cam_from_twin;
  k.source = PoseSource::kManual;
  k.author = store.author();
  return store.PutKeyframe(k, action);
}

}  // namespace twinlabel::app
