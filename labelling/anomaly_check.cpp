#include "labelling/anomaly_check.h"

#include <algorithm>
#include <map>

#include "labelling/sequence_context.h"

namespace twinlabel {
namespace {

bool IsTrackingSource(PoseSource s) {
  return s == PoseSource::kTrackedForward || s == PoseSource::kTrackedBackward || s == PoseSource::kFused ||
         s == PoseSource::kInterpolated;
}

}  // namespace

StatusOr<AnomalyOptions> AnomalyOptionsFromSettings(const ProjectStore& store) {
  AnomalyOptions o;
  const std::map<std::string, double*> fields = {
      {"robust_k", &o.robust_k},
      {"translation_floor_mm", &o.translation_floor_mm},
      {"rotation_floor_deg", &o.rotation_floor_deg},
      {"translation_cap_mm", &o.translation_cap_mm},
      {"rotation_cap_deg", &o.rotation_cap_deg},
      {"min_depth_mm", &o.min_depth_mm},
      {"max_depth_mm", &o.max_depth_mm},
      {"image_margin", &o.image_margin},
      {"min_inliers", &o.min_inliers},
      {"max_reprojection_px", &o.max_reprojection_px},
      {"min_visible_fraction", &o.min_visible_fraction},
      {"disagreement_mm", &o.disagreement_mm},
      {"disagreement_deg", &o.disagreement_deg},
      {"keyframe_mismatch_mm", &o.keyframe_mismatch_mm},
      {"keyframe_mismatch_deg", &o.keyframe_mismatch_deg},
      // Frame evidence (labelling/frame_evidence.h).
      {"black_dark_fraction", &o.content.black_dark_fraction},
      {"blank_contrast", &o.content.blank_contrast},
      {"overexposed_fraction", &o.overexposed_fraction},
      {"overexposed_margin", &o.overexposed_margin},
      {"underexposed_ratio", &o.underexposed_ratio},
      {"blur_sharpness_ratio", &o.blur_sharpness_ratio},
      {"smoke_contrast_ratio", &o.smoke_contrast_ratio},
      {"smoke_sharpness_ratio", &o.smoke_sharpness_ratio},
      {"duplicate_difference", &o.duplicate_difference},
      {"scene_cut_k", &o.scene_cut_k},
      {"scene_cut_min_difference", &o.scene_cut_min_difference},
      {"interpolated_span_s", &o.interpolated_span_s},
      {"low_confidence", &o.low_confidence},
      {"low_confidence_frames", &o.low_confidence_frames},
  };
  auto settings = store.Settings();
  if (!settings.ok()) return settings.status();
  for (const auto& [key, value] : *settings) {
    if (key.rfind("anomaly.", 0) != 0) continue;
    const auto it = fields.find(key.substr(8));
    if (it == fields.end()) return Status::Error("unknown setting '" + key + "'");
    try {
      size_t used = 0;
      *it->second = std::stod(value, &used);
      if (used != value.size()) throw std::invalid_argument(value);
    } catch (const std::exception&) {
      return Status::Error("setting '" + key + "' must be a number, got '" + value + "'");
    }
  }
  if (!o.Check()) return Status::Error("anomaly thresholds in the project settings are inconsistent");
  return o;
}

StatusOr<std::vector<PoseSample>> LoadPoseSamples(const ProjectStore& store, const SequenceRecord& sequence) {
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id);
  if (!poses.ok()) return poses.status();
  std::map<int64_t, PoseSample> by_frame;
  for (const FramePose& p : *poses) {
    PoseSample s;
    s.frame = p.frame;
    s.R = p.cam_from_twin.RotationMatrix();
    s.t = p.cam_from_twin.translation;
    s.is_tracked = IsTrackingSource(p.source);
    s.inliers = p.quality.inliers >= 0 ? static_cast<double>(p.quality.inliers) : -1.0;
    s.reprojection_px = std::isfinite(p.quality.reprojection_px) ? p.quality.reprojection_px : -1.0;
    s.visible_fraction = std::isfinite(p.quality.visible_fraction) ? p.quality.visible_fraction : -1.0;
    s.disagreement_mm = std::isfinite(p.quality.disagreement_mm) ? p.quality.disagreement_mm : -1.0;
    s.is_interpolated = p.source == PoseSource::kInterpolated;
    s.confidence = p.quality.confidence;
    by_frame[p.frame] = s;
  }
  auto arrivals = store.ReadTrackArrivals(sequence.id);
  if (!arrivals.ok()) return arrivals.status();
  for (size_t i = 0; i < keyframes->size(); ++i) {
    const KeyframeRecord& k = (*keyframes)[i];
    PoseSample s;
    s.frame = k.frame;
    s.R = k.cam_from_twin.RotationMatrix();
    s.t = k.cam_from_twin.translation;
    s.is_keyframe = true;
    // Only arrivals from the keyframes that are its neighbours now (older ones are from an earlier layout).
    const int64_t previous = i > 0 ? (*keyframes)[i - 1].frame : -1;
    const int64_t next = i + 1 < keyframes->size() ? (*keyframes)[i + 1].frame : -1;
    for (const TrackArrival& a : *arrivals) {
      if (a.keyframe != k.frame) continue;
      if (a.from_keyframe == previous) {
        s.forward_R = a.cam_from_twin.RotationMatrix();
        s.forward_t = a.cam_from_twin.translation;
      } else if (a.from_keyframe == next) {
        s.backward_R = a.cam_from_twin.RotationMatrix();
        s.backward_t = a.cam_from_twin.translation;
      }
    }
    by_frame[k.frame] = s;
  }
  std::vector<PoseSample> out;
  out.reserve(by_frame.size());
  for (auto& [frame, s] : by_frame) out.push_back(std::move(s));
  return out;
}

StatusOr<AnomalyCheckResult> RunAnomalyCheck(ProjectStore& store, const SequenceRecord& sequence,
                                             const FrameEvidenceOptions& evidence) {
  auto options = AnomalyOptionsFromSettings(store);
  if (!options.ok()) return options.status();
  auto ctx = LoadSequenceContext(store, sequence, false);
  if (!ctx.ok()) return ctx.status();
  auto samples = LoadPoseSamples(store, sequence);
  if (!samples.ok()) return samples.status();
  if (samples->empty() && !evidence.measure_content)
    return Status::Error("sequence '" + sequence.name + "' has no poses to check");
  auto existing = store.ListAnomalies(sequence.id);
  if (!existing.ok()) return existing.status();

  AnomalyCheckResult result;
  result.frames_checked = static_cast<int64_t>(samples->size());
  std::vector<AnomalyFlag> detected = DetectAnomalies(*samples, ctx->twin.Centroid(), ctx->camera, *options);
  auto frame_evidence = DetectFrameEvidence(store, sequence, *samples, *existing, *options, evidence, &result.evidence);
  if (!frame_evidence.ok()) return frame_evidence.status();
  detected.insert(detected.end(), frame_evidence->begin(), frame_evidence->end());
  std::stable_sort(detected.begin(), detected.end(),
                   [](const AnomalyFlag& a, const AnomalyFlag& b) { return a.first < b.first; });
  for (const AnomalyFlag& f : detected) {
    AnomalyRecord r;
    r.sequence_id = sequence.id;
    r.type = AnomalyTypeName(f.type);
    r.first = f.first;
    r.last = f.last;
    r.severity = f.severity;
    r.value = f.value;
    result.open.push_back(r);
  }
  for (const AnomalyRecord& a : *existing) {
    if (a.review != ReviewState::kOpen) {
      ++result.reviewed_kept;
      continue;
    }
  }
  auto ids = store.ReplaceAnomalies(sequence.id, result.open);
  if (!ids.ok()) return ids.status();
  for (size_t i = 0; i < ids->size() && i < result.open.size(); ++i) result.open[i].id = (*ids)[i];
  return result;
}

}  // namespace twinlabel
