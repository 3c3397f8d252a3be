#pragma once
// Keyframe import from, and pose export to, pose-track JSON (assets/pose_track.h). Poses are cam_from_twin
// (OpenCV camera, mm); exported frames carry "source" (provenance name) and "quality" (figures when known).
#include <cstdint>
#include <string>
#include <vector>

#include "assets/pose_track.h"
#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

// The tracking state of a stored frame pose: "tracked" (frame-to-frame, either direction or fused), "reacquired"
// (found again by re-acquisition after a loss), "interpolated", "registered", "imported" or "keyframe". Frames in a
// tracking gap have no pose: exports list them under "gaps".
const char* FrameStateName(const FramePose& pose);

// Which poses an export holds.
enum class PoseSelection {
  kAll,        // keyframes, and computed poses on the other frames
  kKeyframes,  // the experts' poses only
  kTracked,    // computed per-frame poses only (tracked, fused, registered ...)
};
std::optional<PoseSelection> PoseSelectionFromName(const std::string& name);

// The sequence's observed contours as exported: a JSON array of {"id", "frame", "structure", "points": [[x, y]
// ...] (raw video pixels), "closed", "author", "created_at"}, ordered by frame.
StatusOr<nlohmann::json> ObservedContoursJson(const ProjectStore& store, int64_t sequence_id);

// The sequence's poses as a pose-track (camera from the intrinsics stored with the sequence), ordered by frame.
// Each frame's extra gets "source", "quality" and, for keyframes, "keyframe": true with author, note and phase.
// The track's extra gets "observed_contours" (ObservedContoursJson) when the sequence has any.
StatusOr<PoseTrack> ExportPoseTrack(const ProjectStore& store, const SequenceRecord& sequence,
                                    PoseSelection selection);

struct KeyframeImportOptions {
  // Frames to import (empty: every frame of the track). Listed frames missing from the track are an error.
  std::vector<int64_t> frames;
  // Provenance recorded on the new keyframes.
  PoseSource source = PoseSource::kImported;
  // Maximum relative difference between the track's and the sequence's focal lengths before a warning.
  double focal_tolerance = 0.01;
  bool Check() const { return focal_tolerance >= 0; }
};

struct KeyframeImportResult {
  int64_t imported = 0;   // keyframes written
  int64_t replaced = 0;   // of which existed before
  std::vector<std::string> warnings;  // camera size/intrinsics that differ from the sequence's
};

// Writes the track's poses as keyframes of `sequence` in one transaction (one audit row naming `origin`).
// Frames outside the sequence are an error and nothing is written.
StatusOr<KeyframeImportResult> ImportKeyframesFromTrack(ProjectStore& store, const SequenceRecord& sequence,
                                                        const PoseTrack& track, const KeyframeImportOptions& options,
                                                        const std::string& origin);

// Parses "0,300,600" and ranges "0-100" (inclusive) or "0-100:10" (step) into sorted unique frame indices.
StatusOr<std::vector<int64_t>> ParseFrameList(const std::string& text);

}  // namespace twinlabel
