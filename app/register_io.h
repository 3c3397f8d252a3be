#pragma once
// Inputs and outputs shared by the `register` subcommands: point sets from files, poses as {"R": [9], "t": [3]}
// JSON, and printing of a result document (JSON or human-readable).
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel::app {

// A point set (mm) with its normals when the file has one per point (else normals is empty).
struct RegistrationCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

// Any format LoadPointCloud reads (PLY/XYZ/any mesh).
StatusOr<RegistrationCloud> LoadRegistrationCloud(const std::string& path);

// {"R": [9 row-major], "t": [3]} or the first frame of a pose-track JSON.
StatusOr<Rigid3> ReadPoseJson(const std::string& path);

// {"R", "t"}, or the frame `frame` of a pose-track JSON (its first frame when it has no such index).
StatusOr<Rigid3> ReadPoseOfFrame(const std::string& path, int64_t frame);

// Where a one-frame registration of a project starts: `init` (a pose file, see ReadPoseOfFrame), else the frame's
// keyframe, else its stored pose; with the name of where it came from ("init", "keyframe" or the pose source).
StatusOr<std::pair<Rigid3, std::string>> RegistrationStart(const std::string& init, int64_t frame,
                                                           const ProjectStore& store, int64_t sequence_id);

// Stores a registered pose as the frame's manual keyframe (an existing keyframe keeps its note, phase and creation
// time), audited as `action`.
Status WriteRegisteredKeyframe(ProjectStore& store, int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                               const std::string& action);

// {"R": [9 row-major], "t": [3]}, the pose part of every register result; more keys are added by the caller.
nlohmann::json PoseJson(const Rigid3& target_from_source);

// Prints the result as one JSON document (json) or as "key: value" lines, and returns kExitOk.
int PrintRegistration(const nlohmann::json& doc, bool json);

}  // namespace twinlabel::app
