#include "labelling/evaluation.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "labelling/sequence_context.h"
#include "tracking/pose_errors.h"

namespace twinlabel {
namespace {

nlohmann::json StatsJson(const ErrorStats& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"sd", s.sd}, {"max", s.max}};
}

std::string Fmt(const char* format, double a, double b) {
  char buf[96];
  std::snprintf(buf, sizeof buf, format, a, b);
  return buf;
}

std::string MeanSd(const ErrorStats& s, const char* unit) {
  if (s.n == 0) return "-";
  return Fmt("%.2f +- %.2f ", s.mean, s.sd) + unit;
}

// The poses judged, by frame.
StatusOr<std::map<int64_t, Rigid3>> PosesOfSource(const ProjectStore& store, int64_t sequence_id,
                                                  const std::string& source) {
  std::map<int64_t, Rigid3> out;
  if (source == "keyframes") {
    auto keys = store.ListKeyframes(sequence_id);
    if (!keys.ok()) return keys.status();
    for (const KeyframeRecord& k : *keys) out[k.frame] = k.cam_from_twin;
    return out;
  }
  const std::optional<PoseSource> only =
      source == "tracked" ? std::nullopt : PoseSourceFromName(source);
  auto poses = store.ReadFramePoses(sequence_id);
  if (!poses.ok()) return poses.status();
  for (const FramePose& p : *poses)
    if (!only || p.source == *only) out[p.frame] = p.cam_from_twin;
  return out;
}

}  // namespace

bool EvaluationOptions::Check() const {
  return contour.Check() && (source == "tracked" || source == "keyframes" || PoseSourceFromName(source).has_value());
}

ErrorStats Summarise(const std::vector<double>& values) {
  ErrorStats s;
  s.n = static_cast<int64_t>(values.size());
  if (values.empty()) return s;
  double sum = 0;
  for (double v : values) sum += v, s.max = std::max(s.max, v);
  s.mean = sum / static_cast<double>(s.n);
  double var = 0;
  for (double v : values) var += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(var / static_cast<double>(s.n));
  return s;
}

StatusOr<std::vector<SequenceEvaluation>> EvaluateProject(const ProjectStore& store, const EvaluationOptions& options) {
  if (!options.Check())
    return Status::Error("unknown pose source '" + options.source +
                         "' (use tracked, keyframes or a source name such as fused, registered_learned)");
  auto selected = store.SelectSequences(options.sequence);
  if (!selected.ok()) return selected.status();
  std::vector<SequenceRecord> sequences = std::move(*selected);
  std::vector<SequenceEvaluation> out;
  for (const SequenceRecord& seq : sequences) {
    StatusOr<SequenceContext> ctx = LoadSequenceContext(store, seq, /*open_video=*/false);
    if (!ctx.ok()) return ctx.status().WithContext("sequence " + seq.name);
    auto poses = PosesOfSource(store, seq.id, options.source);
    if (!poses.ok()) return poses.status();
    auto keys = store.ListKeyframes(seq.id);
    if (!keys.ok()) return keys.status();
    auto contours = store.ListObservedContours(seq.id);
    if (!contours.ok()) return contours.status();

    SequenceEvaluation e;
    e.sequence = seq.name;
    e.patient_id = seq.patient_id;
    e.frames = static_cast<int64_t>(poses->size());
    const PoseErrorReference reference = MakePoseErrorReference(ctx->twin);
    std::vector<double> t, r, v, origin;
    for (const KeyframeRecord& k : *keys) {
      auto it = poses->find(k.frame);
      if (it == poses->end()) continue;
      const PoseError err = ComparePoses(reference, it->second, k.cam_from_twin);
      t.push_back(err.translation_mm);
      r.push_back(err.rotation_deg);
      v.push_back(err.vertex_mm);
      origin.push_back(err.origin_translation_mm);
    }
    e.labelled_frames = static_cast<int64_t>(t.size());
    e.translation_mm = Summarise(t);
    e.rotation_deg = Summarise(r);
    e.vertex_mm = Summarise(v);
    e.origin_translation_mm = Summarise(origin);

    std::map<std::string, std::vector<double>> mean_px, haus_px, mean_mm, haus_mm;
    for (const ObservedContour& c : *contours) {
      auto it = poses->find(c.frame);
      if (it == poses->end()) {
        ++e.contours_without_pose;
        continue;
      }
      ContourEvaluation ce;
      ce.contour_id = c.id;
      ce.frame = c.frame;
      ce.structure = c.structure;
      StatusOr<ContourError> err =
          ContourAlignmentError(ctx->camera, ctx->twin, c.structure, it->second, c.points_px, c.closed, options.contour);
      if (err.ok()) {
        ce.ok = true;
        ce.error = *err;
        mean_px[c.structure].push_back(err->mean_px);
        haus_px[c.structure].push_back(err->hausdorff_px);
        mean_mm[c.structure].push_back(err->mean_mm);
        haus_mm[c.structure].push_back(err->hausdorff_mm);
      } else {
        ce.problem = err.status().message();
      }
      e.contours.push_back(std::move(ce));
    }
    for (const auto& entry : mean_px) {
      const std::string& name = entry.first;
      StructureContourStats& s = e.by_structure[name];
      s.mean_px = Summarise(entry.second);
      s.hausdorff_px = Summarise(haus_px[name]);
      s.mean_mm = Summarise(mean_mm[name]);
      s.hausdorff_mm = Summarise(haus_mm[name]);
    }
    out.push_back(std::move(e));
  }
  return out;
}

nlohmann::json EvaluationToJson(const std::vector<SequenceEvaluation>& sequences, const std::string& source) {
  nlohmann::json list = nlohmann::json::array();
  for (const SequenceEvaluation& e : sequences) {
    nlohmann::json by = nlohmann::json::object();
    for (const auto& entry : e.by_structure)
      by[entry.first] = {{"mean_px", StatsJson(entry.second.mean_px)},
                         {"hausdorff_px", StatsJson(entry.second.hausdorff_px)},
                         {"mean_mm", StatsJson(entry.second.mean_mm)},
                         {"hausdorff_mm", StatsJson(entry.second.hausdorff_mm)}};
    nlohmann::json contours = nlohmann::json::array();
    for (const ContourEvaluation& c : e.contours) {
      nlohmann::json j = {{"id", c.contour_id}, {"frame", c.frame}, {"structure", c.structure}};
      if (c.ok) {
        j["mean_px"] = c.error.mean_px;
        j["hausdorff_px"] = c.error.hausdorff_px;
        j["mean_mm"] = c.error.mean_mm;
        j["hausdorff_mm"] = c.error.hausdorff_mm;
        j["depth_mm"] = c.error.depth_mm;
        j["symmetric"] = c.error.symmetric;
      } else {
        j["problem"] = c.problem;
      }
      contours.push_back(std::move(j));
    }
    list.push_back({{"sequence", e.sequence},
                    {"patient_id", e.patient_id},
                    {"frames", e.frames},
                    {"labelled_frames", e.labelled_frames},
                    {"translation_mm", StatsJson(e.translation_mm)},
                    {"rotation_deg", StatsJson(e.rotation_deg)},
                    {"vertex_mm", StatsJson(e.vertex_mm)},
                    {"translation_at_file_origin_mm", StatsJson(e.origin_translation_mm)},
                    {"contour", by},
                    {"contours", contours},
                    {"contours_without_pose", e.contours_without_pose}});
  }
  return {{"source", source}, {"sequences", list}};
}

std::string EvaluationReport(const std::vector<SequenceEvaluation>& sequences, const std::string& source) {
  std::string text = "Poses of source '" + source + "' against the labels (keyframes) and the observed contours\n";
  for (const SequenceEvaluation& e : sequences) {
    text += "\nsequence " + e.sequence + " (patient " + (e.patient_id.empty() ? "unknown" : e.patient_id) + ")\n";
    text += "  frames with a pose: " + std::to_string(e.frames) + ", with a label too: " +
            std::to_string(e.labelled_frames) + "\n";
    text += "  translation error:  " + MeanSd(e.translation_mm, "mm") + " (at the twin's centroid; at the mesh file's "
            "origin: " + MeanSd(e.origin_translation_mm, "mm") + ")\n";
    text += "  rotation error:     " + MeanSd(e.rotation_deg, "deg") + "\n";
    text += "  vertex error:       " + MeanSd(e.vertex_mm, "mm") + "\n";
    int64_t failed = 0;
    for (const ContourEvaluation& c : e.contours) failed += c.ok ? 0 : 1;
    text += "  observed contours:  " + std::to_string(e.contours.size() - static_cast<size_t>(failed)) + " measured";
    if (failed > 0) text += ", " + std::to_string(failed) + " not measurable";
    if (e.contours_without_pose > 0) text += ", " + std::to_string(e.contours_without_pose) + " on frames without a pose";
    text += "\n";
    for (const auto& entry : e.by_structure) {
      const StructureContourStats& s = entry.second;
      text += "    " + entry.first + " (" + std::to_string(s.mean_px.n) + "): mean " + MeanSd(s.mean_px, "px") + " (" +
              MeanSd(s.mean_mm, "mm") + "), Hausdorff " + MeanSd(s.hausdorff_px, "px") + " (" +
              MeanSd(s.hausdorff_mm, "mm") + ")\n";
    }
  }
  return text;
}

}  // namespace twinlabel
