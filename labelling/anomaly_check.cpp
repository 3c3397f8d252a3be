#include "labelling/anomaly_check.h"

#include <algorithm>
#include <map>

#include "labelling/review_digest.h"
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

namespace {

std::vector<PoseSample> SamplesOf(const std::vector<KeyframeRecord>& keyframes, const std::vector<FramePose>& poses,
                                  const std::vector<TrackArrival>& arrivals) {
  std::map<int64_t, PoseSample> by_frame;
  for (const FramePose& p : poses) {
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
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const KeyframeRecord& k = keyframes[i];
    PoseSample s;
    s.frame = k.frame;
    s.R = k.cam_from_twin.RotationMatrix();
    s.t = k.cam_from_twin.translation;
    s.is_keyframe = true;
    // Only arrivals from the keyframes that are its neighbours now (older ones are from an earlier layout).
    const int64_t previous = i > 0 ? keyframes[i - 1].frame : -1;
    const int64_t next = i + 1 < keyframes.size() ? keyframes[i + 1].frame : -1;
    for (const TrackArrival& a : arrivals) {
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

}  // namespace

StatusOr<std::vector<PoseSample>> LoadPoseSamples(const ProjectStore& store, const SequenceRecord& sequence) {
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id);
  if (!poses.ok()) return poses.status();
  auto arrivals = store.ReadTrackArrivals(sequence.id);
  if (!arrivals.ok()) return arrivals.status();
  return SamplesOf(*keyframes, *poses, *arrivals);
}

namespace {

bool Overlaps(const AnomalyRecord& a, const AnomalyRecord& b) {
  return a.type == b.type && a.first <= b.last && b.first <= a.last;
}

// The parts of first..last outside every range of `covered` (each inclusive), in frame order.
std::vector<std::pair<int64_t, int64_t>> Uncovered(int64_t first, int64_t last,
                                                   std::vector<std::pair<int64_t, int64_t>> covered) {
  std::sort(covered.begin(), covered.end());
  std::vector<std::pair<int64_t, int64_t>> out;
  int64_t next = first;
  for (const auto& [a, b] : covered) {
    if (b < next) continue;
    if (a > last) break;
    if (a > next) out.emplace_back(next, a - 1);
    next = std::max(next, b + 1);
  }
  if (next <= last) out.emplace_back(next, last);
  return out;
}

std::string ReopenNote(const AnomalyRecord& r) {
  std::string note = "re-opened: poses of frames " + std::to_string(r.first) + ".." + std::to_string(r.last) +
                     " changed since the review (" + ReviewStateName(r.review) + " by " +
                     (r.author.empty() ? "unknown" : r.author) + " at " + r.modified_at + ")";
  if (!r.note.empty()) note += "; review note: " + r.note;
  return note;
}

}  // namespace

StatusOr<AnomalyCheckResult> RunAnomalyCheck(ProjectStore& store, const SequenceRecord& sequence,
                                             const FrameEvidenceOptions& evidence) {
  auto options = AnomalyOptionsFromSettings(store);
  if (!options.ok()) return options.status();
  auto ctx = LoadSequenceContext(store, sequence, false);
  if (!ctx.ok()) return ctx.status();
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id);
  if (!poses.ok()) return poses.status();
  auto arrivals = store.ReadTrackArrivals(sequence.id);
  if (!arrivals.ok()) return arrivals.status();
  const std::vector<PoseSample> samples = SamplesOf(*keyframes, *poses, *arrivals);
  if (samples.empty() && !evidence.measure_content)
    return Status::Error("sequence '" + sequence.name + "' has no poses to check");
  auto existing = store.ListAnomalies(sequence.id);
  if (!existing.ok()) return existing.status();

  AnomalyCheckResult result;
  result.frames_checked = static_cast<int64_t>(samples.size());
  std::vector<AnomalyFlag> flags = DetectAnomalies(samples, ctx->twin.Centroid(), ctx->camera, *options);
  auto frame_evidence = DetectFrameEvidence(store, sequence, samples, *existing, *options, evidence, &result.evidence);
  if (!frame_evidence.ok()) return frame_evidence.status();
  flags.insert(flags.end(), frame_evidence->begin(), frame_evidence->end());
  std::stable_sort(flags.begin(), flags.end(),
                   [](const AnomalyFlag& a, const AnomalyFlag& b) { return a.first < b.first; });
  std::vector<AnomalyRecord> detected;
  for (const AnomalyFlag& f : flags) {
    AnomalyRecord r;
    r.sequence_id = sequence.id;
    r.type = AnomalyTypeName(f.type);
    r.first = f.first;
    r.last = f.last;
    r.severity = f.severity;
    r.value = f.value;
    detected.push_back(r);
  }

  // Each reviewed flag: detected again (same type, overlapping frames) or not; if so, over the same poses or not.
  const PoseDigester digester(*keyframes, *poses);
  std::vector<AnomalyRecord> reviewed;
  for (const AnomalyRecord& a : *existing)
    if (a.review != ReviewState::kOpen) reviewed.push_back(a);
  std::vector<AnomalyRecord> updates;  // re-opened flags and recorded digests, written below
  std::vector<bool> matched(reviewed.size(), false);
  for (size_t i = 0; i < reviewed.size(); ++i) {
    const AnomalyRecord& r = reviewed[i];
    double severity = -1.0, value = 0.0;
    for (const AnomalyRecord& d : detected) {
      if (!Overlaps(r, d)) continue;
      matched[i] = true;
      if (d.severity > severity) {
        severity = d.severity;
        value = d.value;
      }
    }
    if (!matched[i]) {
      ++result.reviewed_not_detected;
      continue;
    }
    const std::string digest = digester.Digest(r.first, r.last);
    if (r.reviewed_digest.empty()) {
      // Reviewed before digests were recorded: the review stands, and from now on changes are noticed.
      AnomalyRecord u = r;
      u.reviewed_digest = digest;
      updates.push_back(u);
      ++result.reviewed_kept;
      ++result.digests_recorded;
    } else if (r.reviewed_digest == digest) {
      ++result.reviewed_kept;
    } else {
      AnomalyRecord u = r;
      u.review = ReviewState::kOpen;
      u.note = ReopenNote(r);
      u.author = store.author();
      u.reviewed_digest.clear();
      u.severity = severity;
      u.value = value;
      updates.push_back(u);
      result.reopened.push_back(u);
    }
  }

  // Detected frames that no matching reviewed (or re-opened) flag covers become new open flags.
  for (const AnomalyRecord& d : detected) {
    std::vector<std::pair<int64_t, int64_t>> covered;
    for (size_t i = 0; i < reviewed.size(); ++i)
      if (matched[i] && Overlaps(reviewed[i], d)) covered.emplace_back(reviewed[i].first, reviewed[i].last);
    for (const auto& [first, last] : Uncovered(d.first, d.last, covered)) {
      AnomalyRecord piece = d;
      piece.first = first;
      piece.last = last;
      result.open.push_back(piece);
    }
  }

  std::vector<int64_t> ids;
  Status written = store.RunInTransaction([&]() -> Status {
    // First the open flags (ReplaceAnomalies drops every open flag), then the re-opened ones, which stay.
    auto stored = store.ReplaceAnomalies(sequence.id, result.open);
    if (!stored.ok()) return stored.status();
    ids = std::move(*stored);
    for (const AnomalyRecord& u : updates) {
      const std::string action = u.review == ReviewState::kOpen ? "reopen_anomaly" : "record_review_digest";
      if (Status s = store.UpdateAnomaly(u, action); !s.ok()) return s;
    }
    return Status::Ok();
  });
  if (!written.ok()) return written;
  for (size_t i = 0; i < ids.size() && i < result.open.size(); ++i) result.open[i].id = ids[i];
  return result;
}

}  // namespace twinlabel
