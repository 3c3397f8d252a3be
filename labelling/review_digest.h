#pragma once
// Digest of the poses under an anomaly flag, stored when the flag is reviewed (AnomalyRecord::reviewed_digest):
// a re-check keeps the review while the digest of the flag's frames is unchanged and re-opens the flag when the
// poses under it changed. Covers the keyframes and the computed frame poses of frames first..last (inclusive):
// frame, source and pose, the rotation matrix rounded to 1e-9 and the translation to 1e-6 mm, so floating-point
// noise of a re-computation does not count as a change; independent of the order of the rows.
#include <cstdint>
#include <string>
#include <vector>

#include "labelling/project_types.h"

namespace twinlabel {

// Holds a sequence's keyframes and frame poses sorted by frame, for the digests of many frame ranges.
class PoseDigester {
 public:
  PoseDigester(const std::vector<KeyframeRecord>& keyframes, const std::vector<FramePose>& poses);

  // "pd1:" followed by 32 hex digits; the same text for an empty range whatever the range.
  std::string Digest(int64_t first, int64_t last) const;

 private:
  struct Row {
    int64_t frame = 0;
    int kind = 0;  // 0 = keyframe, 1 = frame pose (a frame may have both)
    int source = 0;
    int64_t values[12] = {};  // rounded R (row-major, 1e-9) and t (1e-6 mm)
  };
  std::vector<Row> rows_;  // sorted by (frame, kind)
};

// PoseDigester(keyframes, poses).Digest(first, last).
std::string PoseDigest(const std::vector<KeyframeRecord>& keyframes, const std::vector<FramePose>& poses,
                       int64_t first, int64_t last);

}  // namespace twinlabel
