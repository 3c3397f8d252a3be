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

  ExportSelection out;
  for (auto& [frame, f] : by_frame) {
    if ((frame - filter.first) % filter.stride != 0) continue;
    auto it = phase_at.upper_bound(frame);
    f.phase = it == phase_at.begin() ? SurgicalPhase::kNone : std::prev(it)->second;
    if (!filter.phases.empty() && std::find(filter.phases.begin(), filter.phases.end(), f.phase) == filter.phases.end())
      continue;
    bool open = false, excluded = false;
    for (const AnomalyRecord& a : *anomalies) {
      if (frame < a.first || frame > a.last) continue;
      if (a.review == ReviewState::kExcluded) excluded = true;
      if (a.review == ReviewState::kOpen) open = true;
    }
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
