#pragma once
// Types shared by feature tracking, propagation and fusion: per-frame quality figures and pose provenance.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"

namespace twinlabel {

// Where a propagated pose came from. Keyframes are the expert's poses and are never written by tracking.
enum class PoseProvenance { kKeyframe, kTrackedForward, kTrackedBackward, kFused, kInterpolated };

// "keyframe", "tracked_forward", "tracked_backward", "fused", "interpolated".
const char* ProvenanceName(PoseProvenance provenance);
// Inverse of ProvenanceName; nullopt for unknown names.
std::optional<PoseProvenance> ProvenanceFromName(const std::string& name);

// Quality of one tracked frame. Reprojection errors in pixels of the undistorted (pinhole) image.
struct FrameQuality {
  int features = 0;                     // 2D-3D correspondences that reached the pose solver
  int inliers = 0;                      // correspondences within the RANSAC threshold at the final pose
  double inlier_ratio = 0.0;            // inliers / features
  double median_reprojection_px = 0.0;  // median reprojection error of the inliers
  double visible_fraction = 0.0;        // fraction of the twin's sampled vertices projecting into the image
  double disagreement_mm = -1.0;        // fused frames: forward vs backward pose at the twin's radius; -1 otherwise
  double contrast = 1.0;                // texture contrast against the pass's reference (tracked steps; 1 otherwise)
  double confidence = 0.0;              // 0..1 summary of the figures above
  bool relocalised = false;             // the pose came from descriptor matching after tracking was lost
};

// A pose of frame `index` (0-based decoded frame) with its quality.
struct TrackedPose {
  int64_t index = 0;
  Rigid3 cam_from_twin;
  FrameQuality quality;
};

// Why a frame got no pose: nothing to see in the image (black or blank: scope out, lens covered), the twin was
// lost and not found again (out of view, occluded, smoke, too blurred to match), or tracking never got there (an
// open end beyond where its direction stopped).
enum class GapReason { kNoContent, kNotFound, kUnreached };
// "no_content", "not_found", "unreached".
const char* GapReasonName(GapReason reason);

// A frame a tracking direction gave no pose, and why.
struct LostFrame {
  int64_t index = 0;
  GapReason reason = GapReason::kNotFound;
};

// Frames first..last (inclusive) without a pose, for one reason.
struct TrackGapSpan {
  int64_t first = 0;
  int64_t last = 0;
  GapReason reason = GapReason::kNotFound;
};

// Maximal spans of equal reason from frames in increasing order (consecutive frames of one reason join).
std::vector<TrackGapSpan> GapSpans(const std::vector<LostFrame>& frames);

// A propagated pose ready to store: pose, provenance and quality (confidence 0..1).
struct PropagatedPose {
  int64_t index = 0;
  Rigid3 cam_from_twin;
  PoseProvenance provenance = PoseProvenance::kFused;
  FrameQuality quality;
};

}  // namespace twinlabel
