#include <algorithm>
#include <filesystem>
#include <memory>

#include "app/command.h"
#include "app/describe.h"

namespace twinlabel::app {
namespace {

enum class Kind { kProject, kVideo, kMesh, kCalibration, kUnknown };

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Kind Classify(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string name = Lower(fs::path(path).filename().string());
  const std::string ext = Lower(fs::path(path).extension().string());
  if (ext == ".twinlabel") return Kind::kProject;
  if (EndsWith(name, ".twin.json") || name == "twin.json") return Kind::kMesh;
  for (const char* e : {".mp4", ".mov", ".mkv", ".avi", ".ogv", ".webm", ".m4v", ".mpg", ".mpeg", ".h264", ".hevc"})
    if (ext == e) return Kind::kVideo;
  for (const char* e : {".stl", ".obj", ".ply", ".fbx", ".dae", ".3mf", ".gltf", ".glb", ".vtk", ".off"})
    if (ext == e) return Kind::kMesh;
  for (const char* e : {".yaml", ".yml", ".xml", ".txt", ".4x4"})
    if (ext == e) return Kind::kCalibration;
  if (fs::is_directory(path)) {
    // A folder of meshes is a twin; a folder of images is a video.
    for (const auto& entry : fs::directory_iterator(path)) {
      const std::string e = Lower(entry.path().extension().string());
      if (e == ".png" || e == ".jpg" || e == ".jpeg") return Kind::kVideo;
    }
    return Kind::kMesh;
  }
  return Kind::kUnknown;
}

}  // namespace

void SetupInfo(CLI::App& command, Runner& run) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  command.add_option("PATH", *path, "video, mesh, twin, calibration or project file")->required();
  command.add_flag("--json", *json, "print one JSON document on stdout");
  run = [path, json]() {
    if (!std::filesystem::exists(*path)) return Fail("no such file: " + *path);
    StatusOr<nlohmann::json> doc = Status::Error("unknown file type (by extension): " + *path);
    switch (Classify(*path)) {
      case Kind::kProject: doc = DescribeProject(*path); break;
      case Kind::kVideo: doc = DescribeVideo(*path); break;
      case Kind::kMesh: doc = DescribeMeshOrTwin(*path); break;
      case Kind::kCalibration: doc = DescribeCalibration(*path); break;
      case Kind::kUnknown: break;
    }
    if (!doc.ok()) return Fail(doc.status().WithContext(*path));
    if (*json) PrintJson(*doc); else PrintHuman(*doc);
    return kExitOk;
  };
}

}  // namespace twinlabel::app
