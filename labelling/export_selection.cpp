#include "labelling/export_selection.h"

#include <algorithm>
#include <map>

namespace twinlabel {

StatusOr<ExportSelection> SelectExportFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                             const ExportFilter& filter) {
  if (!filter.Check()) return Status::Error("export filter: stride must be > 0 and the frame range non-empty");
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id, filter.first, filter.last);
  if (!poses.ok()) return poses.status();
  auto anomalies = store.ListAnomalies(sequence.id);
  if (!anomalies.ok()) return anomalies.status();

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
  int64_t open_count = 0, excluded_count = 0;
  auto count = [&](const AnomalyRecord& a, int64_t delta) {
    (a.review == ReviewState::kExcluded ? excluded_count : open_count) += delta;
  };

  ExportSelection out;
  for (auto& [frame, f] : by_frame) {
    if ((frame - filter.first) % filter.stride != 0) continue;
    auto it = phase_at.upper_bound(frame);
    f.phase = it == phase_at.begin() ? SurgicalPhase::kNone : std::prev(it)->second;
    if (!filter.phases.empty() && std::find(filter.phases.begin(), filter.phases.end(), f.phase) == filter.phases.end())
      continue;
    // A flag with last < frame has first <= last < frame, so it entered before it leaves.
    for (; entered < by_first.size() && by_first[entered]->first <= frame; ++entered) count(*by_first[entered], 1);
    for (; left < by_last.size() && by_last[left]->last < frame; ++left) count(*by_last[left], -1);
    const bool open = open_count > 0, excluded = excluded_count > 0;
    if (excluded) {
      ++out.excluded_review;
      continue;
    }
    if (open && !filter.include_flagged) {
      ++out.excluded_flagged;
      continue;
    }
    out.frames.push_back(f);
  }
  return out;
}

}  // namespace twinlabel
