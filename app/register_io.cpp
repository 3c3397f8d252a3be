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

}  // namespace twinlabel::app
