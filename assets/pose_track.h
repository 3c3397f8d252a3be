#pragma once
// Pose-track JSON, the interchange format of shared/CONVENTIONS.md: K, size, fps, optional dist, and per frame
// {index, R (row-major), t (mm)} meaning cam_from_twin. Unknown keys are kept in `extra`.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct PoseTrackFrame {
  int64_t index = 0;
  Rigid3 cam_from_twin;
  nlohmann::json extra = nlohmann::json::object();  // e.g. "source", "quality"
};

struct PoseTrack {
  CameraModel camera;
  double fps = 0.0;
  std::vector<PoseTrackFrame> frames;
  // Further top-level keys written with the track (e.g. "gaps", "observed_contours") and read back; keys of the
  // format itself are never replaced.
  nlohmann::json extra = nlohmann::json::object();
};

StatusOr<PoseTrack> ReadPoseTrack(const std::string& path);
StatusOr<PoseTrack> ParsePoseTrack(const nlohmann::json& doc);
nlohmann::json PoseTrackToJson(const PoseTrack& track);
Status WritePoseTrack(const std::string& path, const PoseTrack& track);

}  // namespace twinlabel
