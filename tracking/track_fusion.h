#pragma once
// Fusion of the forward and backward tracks of one keyframe interval: drift correction at the far keyframe,
// quality- and distance-weighted SE(3) blending, and interpolation of frames neither direction reached.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/rigid3.h"
#include "tracking/track_types.h"

namespace twinlabel {

struct FusionOptions {
  // Spread the residual between a track's pose at the far keyframe and the keyframe pose along the interval.
  bool drift_correction = true;
  // A track whose residual at the far keyframe is above these limits is not corrected (and gets less weight).
  double max_correction_mm = 30.0;
  double max_correction_rad = 0.35;
  // A track that restarted on the way (re-acquired, loop-closed: poses marked relocalised) carries no drift from
  // before its last restart into the arrival, so the residual is spread over the frames since that restart only,
  // growing from what the restart's own error is worth (this many frames of drift) to all of it at the keyframe.
  // Without a restart it grows from none at the near keyframe (exact) to all of it.
  double restart_error_frames = 30.0;
  // Fill frames that neither direction reached by SE(3) interpolation between the nearest poses on both sides.
  bool interpolate_gaps = true;
  // Runs of at most this many frames with content that neither direction posed are interpolated (0.25 s at 60 fps:
  // a blur burst, a brief occlusion); longer runs, and any run holding a frame with no content (black, blank),
  // stay without a pose and become gaps. -1: no limit (still never across frames without content).
  int max_interpolated_frames = 15;
  // Confidence given to interpolated poses.
  double interpolated_confidence = 0.1;
  // Forward/backward disagreement (mm at the twin's radius) that halves a fused frame's confidence.
  double disagreement_scale_mm = 3.0;
  // Rotation and blending are done about this twin-frame point (mm); usually the twin's centroid.
  Eigen::Vector3d pivot_in_twin = Eigen::Vector3d::Zero();
  // Radius (mm) used to turn a rotation difference into a distance on the twin's surface.
  double twin_radius_mm = 50.0;
  bool Check() const;
};

// Interpolates two cam_from_twin poses at s in [0, 1] with the rotation taken about `pivot_in_twin`, so that
// blending does not swing the twin around the camera centre.
Rigid3 InterpolateAboutPivot(const Rigid3& a, const Rigid3& b, double s, const Eigen::Vector3d& pivot_in_twin);

// Approximate mean displacement (mm) of twin points at `radius_mm` around the pivot between two poses.
double PoseDifferenceMm(const Rigid3& a, const Rigid3& b, const Eigen::Vector3d& pivot_in_twin, double radius_mm);

// One interval k0 < k1 with its keyframe poses and both tracks. `forward` holds frames k0+1, k0+2, ... in
// increasing order and may stop early or include k1; `backward` holds k1-1, k1-2, ... and may include k0.
struct IntervalTracks {
  int64_t k0 = 0;
  int64_t k1 = 0;
  Rigid3 pose0;
  Rigid3 pose1;
  std::vector<TrackedPose> forward;
  std::vector<TrackedPose> backward;
  // Frames either direction found without content (black or blank): they never get a pose.
  std::vector<int64_t> no_content;
};

struct IntervalFusionResult {
  // One pose per frame strictly between k0 and k1 that got a pose, in increasing order.
  std::vector<PropagatedPose> poses;
  bool forward_reached = false;   // the forward track has a pose for k1
  bool backward_reached = false;  // the backward track has a pose for k0
  double forward_residual_mm = -1.0;  // PoseDifferenceMm of the track at the far keyframe; -1 when not reached
  double backward_residual_mm = -1.0;
  int num_fused = 0;
  int num_forward_only = 0;
  int num_backward_only = 0;
  int num_interpolated = 0;
  // Frames strictly between k0 and k1 left without a pose, as spans with their reason; num_lost counts them.
  std::vector<TrackGapSpan> gaps;
  int num_lost = 0;
};

// Fuses the tracks of one interval. Frames with both tracks are `fused`, frames with one are `tracked_forward`
// or `tracked_backward`; a short run with neither is `interpolated` (when enabled) between its neighbours, unless it
// holds a frame without content; what is left is a gap.
IntervalFusionResult FuseInterval(const IntervalTracks& tracks, const FusionOptions& options);

// Poses of an open end (before the first or after the last keyframe): the one track as it is, with provenance
// tracked_forward (forward = true) or tracked_backward. Never extrapolated past where tracking stopped.
std::vector<PropagatedPose> OpenEndPoses(const std::vector<TrackedPose>& track, bool forward);

// The gaps of an open end covering frames first..last: the track's lost frames with their reasons, and the frames
// it never reached (it stopped early) as `unreached`.
std::vector<TrackGapSpan> OpenEndGaps(const std::vector<TrackedPose>& track, const std::vector<LostFrame>& lost,
                                      int64_t first, int64_t last);

}  // namespace twinlabel
