#include "labelling/export_selection.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "labelling/anomaly_detection.h"
#include "labelling/frame_evidence.h"

namespace twinlabel {
namespace {

// Which open flag names a frame's exclusion when several cover it: frame-content flags first (they say the image
// cannot support a label), then the pose checks, each in AnomalyType order; unknown types last.
int FlagRank(const std::string& type) {
  const auto t = AnomalyTypeFromName(type);
  if (!t) return 100000;
  return (IsFrameContentAnomaly(*t) ? 0 : 1000) + static_cast<int>(*t);
}

// The open flag type of highest rank among the active ones (count > 0), or empty.
std::string BestFlag(const std::map<std::string, int64_t>& active, bool content_only) {
  std::string best;
  int best_rank = 0;
  for (const auto& [type, count] : active) {
    if (count <= 0) continue;
    const int rank = FlagRank(type);
    if (content_only && rank >= 1000) continue;
    if (best.empty() || rank < best_rank) {
      best = type;
      best_rank = rank;
    }
  }
  return best;
}

}  // namespace

StatusOr<ExportSelection> SelectExportFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                             const ExportFilter& filter) {
  if (!filter.Check())
    return Status::Error("export filter: stride must be > 0, the frame range non-empty and min confidence in 0..1");
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id, filter.first, filter.last);
  if (!poses.ok()) return poses.status();
  auto anomalies = store.ListAnomalies(sequence.id);
  if (!anomalies.ok()) return anomalies.status();
  auto gaps = store.ReadTrackGaps(sequence.id, filter.first, filter.last);
  if (!gaps.ok()) return gaps.status();
  auto content_checked = store.GetSetting(ContentCheckSettingKey(sequence.id));
  if (!content_checked.ok()) return content_checked.status();

  std::map<int64_t, ExportFrame> by_frame;
  for (const FramePose& p : *poses) by_frame[p.frame] = {p.frame, p.cam_from_twin, p.source, p.quality, false, {}};
  std::map<int64_t, SurgicalPhase> phase_at;  // keyframe frame -> phase
  for (const KeyframeRecord& k : *keyframes) {
    phase_at[k.frame] = k.phase;
    if (k.frame < filter.first || k.frame > filter.last) continue;
    ExportFrame f;
    f.frame = k.frame;
    f.cam_from_twin = k.cam_from_twin;
    f.source = k.source;
    f.is_keyframe = true;
    by_frame[k.frame] = f;
  }

  // The open and excluded flags covering the current frame, kept by a sweep in frame order: flags enter when the
  // frame reaches their first frame and leave after their last, so a selection costs O((frames + flags) log flags)
  // (it looked at every flag for every frame, quadratic at 300,000 frames with thousands of flags).
  std::vector<const AnomalyRecord*> by_first, by_last;
  for (const AnomalyRecord& a : *anomalies) {
    if (a.first > a.last || (a.review != ReviewState::kOpen && a.review != ReviewState::kExcluded)) continue;
    by_first.push_back(&a);
    by_last.push_back(&a);
  }
  std::sort(by_first.begin(), by_first.end(), [](auto* a, auto* b) { return a->first < b->first; });
  std::sort(by_last.begin(), by_last.end(), [](auto* a, auto* b) { return a->last < b->last; });
  size_t entered = 0, left = 0;
  int64_t excluded_count = 0;
  std::map<std::string, int64_t> open_by_type;
  auto count = [&](const AnomalyRecord& a, int64_t delta) {
    if (a.review == ReviewState::kExcluded) excluded_count += delta;
    else open_by_type[a.type] += delta;
  };
  std::vector<TrackGap> sorted_gaps = *gaps;
  std::sort(sorted_gaps.begin(), sorted_gaps.end(), [](const TrackGap& a, const TrackGap& b) { return a.first < b.first; });
  size_t gap = 0;

  // Every frame of the range is considered: the sequence's frames, and any posed frame beyond its recorded count.
  int64_t end = filter.first - 1;
  if (sequence.frame_count > 0) end = std::min(filter.last, sequence.frame_count - 1);
  if (!by_frame.empty()) end = std::max(end, by_frame.rbegin()->first);

  ExportSelection out;
  ExportExclusions& ex = out.exclusions;
  ex.sequence = sequence.name;
  ex.content_checked = content_checked->has_value();
  int64_t previous_considered = -1;
  auto next_pose = by_frame.begin();
  for (int64_t frame = filter.first; frame <= end; frame += filter.stride) {
    while (next_pose != by_frame.end() && next_pose->first < frame) ++next_pose;
    ExportFrame* f = next_pose != by_frame.end() && next_pose->first == frame ? &next_pose->second : nullptr;
    auto it = phase_at.upper_bound(frame);
    const SurgicalPhase phase = it == phase_at.begin() ? SurgicalPhase::kNone : std::prev(it)->second;
    if (!filter.phases.empty() && std::find(filter.phases.begin(), filter.phases.end(), phase) == filter.phases.end())
      continue;
    // A flag with last < frame has first <= last < frame, so it entered before it leaves.
    for (; entered < by_first.size() && by_first[entered]->first <= frame; ++entered) count(*by_first[entered], 1);
    for (; left < by_last.size() && by_last[left]->last < frame; ++left) count(*by_last[left], -1);
    while (gap < sorted_gaps.size() && sorted_gaps[gap].last < frame) ++gap;
    const TrackGap* in_gap = gap < sorted_gaps.size() && sorted_gaps[gap].first <= frame ? &sorted_gaps[gap] : nullptr;
    ++ex.frames_considered;

    std::string reason, detail;
    const bool computed = f && !f->is_keyframe;
    if (in_gap && !(f && f->is_keyframe)) {
      reason = "tracking_gap";
      detail = in_gap->reason;
    } else if (!f) {
      reason = "no_pose";
    } else if (excluded_count > 0) {
      reason = "reviewer_excluded";
      ++out.excluded_review;
    } else if (const std::string content = filter.include_flagged ? "" : BestFlag(open_by_type, true);
               !content.empty()) {
      reason = "flag:" + content;
    } else if (computed && f->source == PoseSource::kInterpolated && !filter.include_interpolated) {
      reason = "interpolated";
    } else if (computed && f->source != PoseSource::kInterpolated && filter.min_confidence > 0 &&
               std::isfinite(f->quality.confidence) && f->quality.confidence < filter.min_confidence) {
      reason = "low_confidence";
    } else if (const std::string other = filter.include_flagged ? "" : BestFlag(open_by_type, false);
               !other.empty()) {
      reason = "flag:" + other;
    }
    if (reason.empty()) {
      f->phase = phase;
      out.frames.push_back(*f);
      ++ex.frames_selected;
      previous_considered = frame;
      continue;
    }
    if (f && reason.rfind("flag:", 0) == 0) ++out.excluded_flagged;
    ++ex.counts[reason];
    if (!ex.ranges.empty() && ex.ranges.back().last == previous_considered && ex.ranges.back().reason == reason &&
        ex.ranges.back().detail == detail) {
      ex.ranges.back().last = frame;
      ++ex.ranges.back().frames;
    } else {
      ex.ranges.push_back({frame, frame, 1, reason, detail});
    }
    previous_considered = frame;
  }
  return out;
}

nlohmann::json ExclusionsJson(const std::vector<ExportExclusions>& sequences, const ExportFilter& filter) {
  nlohmann::json seqs = nlohmann::json::array();
  std::map<std::string, int64_t> totals;
  int64_t considered = 0, selected = 0;
  for (const ExportExclusions& e : sequences) {
    nlohmann::json ranges = nlohmann::json::array();
    for (const ExcludedRange& r : e.ranges) {
      nlohmann::json j = {{"first", r.first}, {"last", r.last}, {"frames", r.frames}, {"reason", r.reason}};
      if (!r.detail.empty()) j["detail"] = r.detail;
      ranges.push_back(j);
    }
    for (const auto& [reason, n] : e.counts) totals[reason] += n;
    considered += e.frames_considered;
    selected += e.frames_selected;
    seqs.push_back({{"sequence", e.sequence},
                    {"content_checked", e.content_checked},
                    {"frames_considered", e.frames_considered},
                    {"frames_selected", e.frames_selected},
                    {"counts", e.counts},
                    {"ranges", ranges}});
  }
  return {{"rules",
           {{"include_flagged", filter.include_flagged},
            {"include_interpolated", filter.include_interpolated},
            {"min_confidence", filter.min_confidence},
            {"stride", filter.stride}}},
          {"frames_considered", considered},
          {"frames_selected", selected},
          {"frames_excluded", considered - selected},
          {"counts", totals},
          {"sequences", seqs}};
}

}  // namespace twinlabel
