#pragma once
// `twinlabel evaluate`: how far a project's poses of one source are from its labels and from the contours the
// experts observed, per sequence (patient), as the kidney study's Table 1 reports it. Pose errors are taken on the
// frames that have both a pose of the source and a keyframe (the label), as tracking/pose_errors.h defines them
// (docs/metrics.md): translation at the twin's centroid (mm), rotation as the geodesic angle (deg) and the mean
// parenchyma vertex distance (mm); the translation at the mesh file's origin is an extra figure. Contour errors
// are taken on every observed contour of a frame with a pose of the source (tracking/contour_metrics.h).
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "labelling/project_store.h"
#include "tracking/contour_metrics.h"

namespace twinlabel {

struct EvaluationOptions {
  std::string sequence;  // name or id; empty = every sequence
  // Which poses are judged: "tracked" (every stored per-frame pose), "keyframes" (the labels themselves: pose errors
  // are then zero, the contour errors are those of the labels) or a pose source name ("fused", "registered_learned" ...).
  std::string source = "tracked";
  ContourMetricsOptions contour;
  bool Check() const;
};

// Mean, standard deviation (population) and maximum of n values; all 0 when n is 0.
struct ErrorStats {
  int64_t n = 0;
  double mean = 0;
  double sd = 0;
  double max = 0;
};
ErrorStats Summarise(const std::vector<double>& values);

struct ContourEvaluation {
  int64_t contour_id = 0;
  int64_t frame = 0;
  std::string structure;
  bool ok = false;
  std::string problem;  // why it could not be measured (structure not in view ...) when !ok
  ContourError error;
};

struct StructureContourStats {
  ErrorStats mean_px, hausdorff_px, mean_mm, hausdorff_mm;
};

struct SequenceEvaluation {
  std::string sequence;
  std::string patient_id;
  int64_t frames = 0;           // frames with a pose of the source
  int64_t labelled_frames = 0;  // of which have a keyframe
  ErrorStats translation_mm, rotation_deg, vertex_mm;
  ErrorStats origin_translation_mm;  // |t_pred - t_label|, at the mesh file's origin (not the organ)
  std::vector<ContourEvaluation> contours;                // every observed contour on a posed frame
  std::map<std::string, StructureContourStats> by_structure;  // over the measured ones
  int64_t contours_without_pose = 0;                      // observed on frames the source has no pose for
};

// Evaluates every selected sequence. Fails on an unknown sequence or source, or when a sequence's twin cannot be
// loaded; a contour that cannot be measured is reported in its ContourEvaluation, not as a failure.
StatusOr<std::vector<SequenceEvaluation>> EvaluateProject(const ProjectStore& store, const EvaluationOptions& options);

// {"source", "sequences": [{"sequence", "patient_id", "frames", "labelled_frames", "translation_mm": {n, mean, sd,
// max}, "rotation_deg", "vertex_mm", "translation_at_file_origin_mm", "contour": {STRUCTURE: {"mean_px",
// "hausdorff_px", "mean_mm", "hausdorff_mm"}},
// "contours": [{"id", "frame", "structure", "mean_px", ...} or {"id", "frame", "structure", "problem"}],
// "contours_without_pose"}]}.
nlohmann::json EvaluationToJson(const std::vector<SequenceEvaluation>& sequences, const std::string& source);

// The Table-1-style text report: one block per sequence with its pose errors (mean +- sd) and contour errors per
// structure.
std::string EvaluationReport(const std::vector<SequenceEvaluation>& sequences, const std::string& source);

}  // namespace twinlabel
