#include "labelling/export_resume.h"

#include <filesystem>
#include <fstream>

#include "labelling/export_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
constexpr const char* kStateFile = "export_state.json";

// "key: was X, now Y" for every key that differs between two objects.
std::string Differences(const nlohmann::json& was, const nlohmann::json& now) {
  std::string out;
  auto add = [&](const std::string& key, const nlohmann::json& a, const nlohmann::json& b) {
    out += (out.empty() ? "" : "; ") + key + ": was " + (a.is_null() ? std::string("absent") : a.dump()) + ", now " +
           (b.is_null() ? std::string("absent") : b.dump());
  };
  for (const auto& item : now.items()) {
    const nlohmann::json a = was.contains(item.key()) ? was.at(item.key()) : nlohmann::json();
    if (a != item.value()) add(item.key(), a, item.value());
  }
  for (const auto& item : was.items())
    if (!now.contains(item.key())) add(item.key(), item.value(), nlohmann::json());
  return out;
}

bool HoldsFiles(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.is_regular_file(ec)) return true;
  return false;
}

}  // namespace

nlohmann::json CameraSignature(const CameraModel& camera) {
  const Eigen::Matrix3d K = camera.K();
  std::vector<double> k(9), dist;
  for (int i = 0; i < 9; ++i) k[i] = K(i / 3, i % 3);
  for (int i = 0; i < camera.num_dist; ++i) dist.push_back(camera.dist[i]);
  return {{"K", k}, {"dist", dist}, {"width", camera.width}, {"height", camera.height}};
}

Status CheckAndRecordExportSignature(const std::string& out_dir, const ExportSignature& signature) {
  const fs::path out(out_dir);
  const fs::path state_path = out / kStateFile;
  nlohmann::json state = {{"global", signature.global}, {"folders", nlohmann::json::object()}};
  const std::string advice = "; export to a new --out folder, or delete " + out.string() + " to export again";
  std::error_code ec;
  if (fs::exists(state_path, ec)) {
    std::ifstream in(state_path);
    nlohmann::json old = nlohmann::json::parse(in, nullptr, false);
    if (old.is_discarded() || !old.is_object() || !old.contains("global") || !old.contains("folders"))
      return Status::Error(state_path.string() + " is not a twinlabel export record" + advice);
    bool any_images = false;  // a record without images (a run that failed early) binds nothing
    for (const auto& item : old["folders"].items()) any_images = any_images || HoldsFiles(out / item.key());
    if (old["global"] != signature.global && any_images)
      return Status::Error("the export in " + out.string() + " was made with other settings (" +
                           Differences(old["global"], signature.global) + "); its images would be mixed with new ones" +
                           advice);
    if (old["global"] == signature.global) state["folders"] = old["folders"];
  }
  for (const auto& [folder, sig] : signature.folders) {
    if (state["folders"].contains(folder)) {
      const nlohmann::json& was = state["folders"][folder];
      if (was != sig && HoldsFiles(out / folder))
        return Status::Error("the images in " + (out / folder).string() + " were made with another camera or sequence (" +
                             Differences(was, sig) + "); they would be mixed with new ones" + advice);
    } else if (HoldsFiles(out / folder)) {
      return Status::Error((out / folder).string() +
                           " already holds images of an export with no record of how they were made" + advice);
    }
    state["folders"][folder] = sig;
  }
  if (Status s = export_util::MakeDirs(out.string()); !s.ok()) return s;
  return export_util::WriteTextAtomic(state_path.string(), state.dump(1) + "\n");
}

}  // namespace twinlabel
