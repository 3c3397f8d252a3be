#pragma once
// Expert time per keyframe, from the audit log: the workstation records when a keyframe's work was opened
// ("open_frame": the first pose edit on a frame that is not a keyframe; "open_proposal": a proposal shown in
// Review > Proposals), and the store records when a keyframe was set ("set_keyframe") or a proposal accepted
// ("accept_proposal"), all with the target "sequence S frame F". The seconds from the latest opening of a frame by
// an author to that author's keyframe write are one sample, manual or proposed. Shown by `twinlabel info` and the
// Review tab.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "labelling/project_types.h"

namespace twinlabel {

// The audit target of a frame, as the store writes it for keyframe rows: "sequence <id> frame <frame>".
std::string FrameTarget(int64_t sequence_id, int64_t frame);

// The audit actions of the openings.
inline constexpr const char* kOpenFrameAction = "open_frame";
inline constexpr const char* kOpenProposalAction = "open_proposal";

struct KeyframeTimeStats {
  int count = 0;
  double median_s = 0;
  double p90_s = 0;
};

// Per author: manual keyframes and accepted proposals.
struct KeyframeTiming {
  std::map<std::string, KeyframeTimeStats> manual, proposed;
  bool empty() const { return manual.empty() && proposed.empty(); }
};

// Pairs each keyframe write with its author's latest opening of the same target before it (one opening serves one
// write; a write without an opening is not timed; an undone write, "undo:<action>" of the same target, is dropped). `entries` oldest first, as ReadAudit gives them.
KeyframeTiming ComputeKeyframeTiming(const std::vector<AuditEntry>& entries);

// {"manual": {author: {"count", "median_s", "p90_s"}}, "proposed": {...}}.
nlohmann::json KeyframeTimingJson(const KeyframeTiming& timing);

// Seconds since the epoch of an ISO 8601 UTC time as the store writes it ("2025-01-31T12:00:00.123Z"); NaN when
// it cannot be read.
double ParseAuditTime(const std::string& iso);

}  // namespace twinlabel
