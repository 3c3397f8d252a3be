#pragma once
// Propagation of keyframe poses through a video: one direction from a keyframe (stopping when quality falls
// below a threshold), and whole keyframe intervals tracked forward and backward and fused.
#include <atomic>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/feature_tracker.h"
#include "tracking/frame_content.h"
#include "tracking/static_overlay.h"
#include "tracking/track_fusion.h"
#include "tracking/track_types.h"
#include "tracking/view_database.h"

namespace twinlabel {

// Gives the decoded image (BGR or grey, the camera's size) of a 0-based frame index. Sequential increasing
// requests should be cheap (a video decoder); other orders are served through a cache by the functions below.
using FrameSource = std::function<StatusOr<cv::Mat>(int64_t index)>;

struct PropagationOptions {
  FeatureTrackerOptions tracker;
  FusionOptions fusion;  // its pivot and radius are replaced by the twin's centroid and half bounding-box diagonal
  // Frames whose confidence falls below this are not given a pose and count as lost.
  double min_confidence = 0.3;
  // Re-acquisition: a direction never gives up. Frames without content (black, blank) get no pose; after a loss,
  // every frame with content is searched for the twin (local relocalisation around the last pose during the first
  // max_lost_frames lost frames, and the view database with no prior on every one) until it is found again and
  // verified. Off: a direction stops after max_lost_frames consecutive lost frames (the earlier behaviour).
  bool reacquire = true;
  // Consecutive lost frames with local relocalisation (and, without re-acquisition, after which a direction stops).
  int max_lost_frames = 15;
  // Long losses (dense smoke, the organ out of view) are searched less often: every frame for the first 10 lost
  // frames with content, every 2nd up to 40, then every `max_reacquire_stride`-th (1: every frame). A frame skipped
  // stays lost; the other direction of an interval usually covers it.
  int max_reacquire_stride = 4;
  // Back-fill: after a re-acquisition, a second tracker starts at the re-acquired frame and tracks back over the
  // frames lost just before it (at most this many; a short insert without content, up to track_across_gap_frames,
  // is crossed as the tracker crosses it, a longer one ends it), so the frames after an interruption are tracked
  // from the side where the twin was found again. 0: off.
  int max_backfill_frames = 120;
  // The texture contrast below which a back-fill step is a loss (FeatureTrackerOptions::min_contrast for the
  // tracking passes). A back-filled pose ends the chain: it seeds no view and no later step, so a drift in haze
  // stays on the frames it is measured on instead of spreading downstream.
  double backfill_min_contrast = 0.07;
  // After at most this many frames without content (a black or blank insert) that interrupted a good track, the
  // tracker first follows its features across the gap from the last image (the motion model spanning the gap)
  // before searching: the camera seldom moves far in a fraction of a second. 0: always search.
  int track_across_gap_frames = 30;
  // Loop closure: while tracking (with re-acquisition on), every this many frames the image is matched against the
  // view of the keyframe the pass started from, whose pose is exact (ViewDatabase::MatchKeyframe: verified, inliers
  // refined against the view's appearance). A match that differs from the tracked pose by more than
  // loop_closure_min_mm, and less than loop_closure_max_mm, restarts the tracker there and spreads the correction
  // back over the frames since the last restart: the drift built up since the keyframe (or inherited from a
  // re-acquisition against a tracked view) is reset. The frame is stored as re-acquired. Only the pass's own
  // keyframe is used, never the far one: the arrival at the far keyframe stays an independent check of it (a
  // misplaced keyframe is flagged, not followed). 0: off.
  // A closure is taken only when the tracked pose is off by more than loop_closure_sigmas times the match's own
  // expected error (ViewDatabase: Reacquisition::sigma_mm): a closure that cannot tell drift from its own noise
  // would add noise to a good track.
  int loop_closure_every = 60;
  double loop_closure_min_mm = 0.5;
  double loop_closure_max_mm = 20.0;
  double loop_closure_sigmas = 3.0;
  // Learn a burned-in overlay (static pixels on strong edges) and keep features and matches off it.
  bool mask_static_overlay = true;
  FrameContentOptions content;
  ViewDatabaseOptions database;
  StaticOverlayOptions overlay;
  // Grey frames kept in memory for the backward pass of an interval; longer ranges are re-decoded in chunks.
  int max_cached_frames = 400;
  // Videos wider than this are tracked at half size (or a quarter, ...): the image-sized work (pyramids, twin
  // rendering, detection) falls fourfold while sub-pixel KLT on the reduced image still resolves well under a
  // full-resolution pixel. 0: always full size.
  int max_tracking_width = 960;
  bool Check() const;
};

// Callbacks of a long propagation: progress in frames processed (called from the calling thread) and a
// cancel flag checked every frame.
struct PropagationHooks {
  std::function<void(int64_t frames_done)> progress;
  const std::atomic<bool>* cancel = nullptr;
};

struct PropagationResult {
  std::vector<TrackedPose> poses;  // in the order tracked (start excluded)
  std::vector<LostFrame> lost;     // frames without a pose, in the order stepped, with why
  bool completed = false;          // reached `end`
  bool cancelled = false;
  std::string stop_reason;         // why it stopped early
  int lost_frames = 0;             // frames without a pose before it stopped or completed
  int relocalisations = 0;         // poses found again after a loss (local relocalisation or the view database)
  int reacquisitions = 0;          // of which by the view database
  double reacquire_ms = 0.0;       // time spent searching for the twin after losses (view database)
  int reacquire_attempts = 0;
  int backfilled = 0;              // lost frames tracked back from a later re-acquisition (in poses, not lost)
  int loop_closures = 0;           // tracked poses reset onto a keyframe view's match
  int loop_closure_attempts = 0;
  double loop_closure_ms = 0.0;
};

// What the passes over one stretch of video share: the view database that re-acquisition matches against and
// the learned overlay mask. TrackInterval gives one to both its directions, so the backward pass can re-acquire
// from views the forward pass stored.
class TrackingMemory {
 public:
  // `camera` is the video's camera; views are kept at the tracking size (see max_tracking_width).
  TrackingMemory(const CameraModel& camera, const PatientTwin& twin, const PropagationOptions& options);
  ViewDatabase& database() { return database_; }
  StaticOverlay& overlay() { return overlay_; }

 private:
  ViewDatabase database_;
  StaticOverlay overlay_;
};

// Tracks from frame `start` (pose known) to `end` inclusive, one frame at a time towards `end` (either
// direction). Frames are requested from `frames` in stepping order.
// With re-acquisition on, `memory` (made here when null) holds the views it adds and matches against.
PropagationResult Propagate(const FrameSource& frames, int64_t start, int64_t end, const Rigid3& start_pose,
                            const CameraModel& camera, const PatientTwin& twin, const PropagationOptions& options,
                            const PropagationHooks& hooks = {}, TrackingMemory* memory = nullptr);

struct IntervalTrackingResult {
  PropagationResult forward;
  PropagationResult backward;
  IntervalFusionResult fusion;
  Status status;  // a failure to read frames or to start; fusion then holds only what could be done
};

// Tracks the interval k0 < k1 forward from k0 and backward from k1 and fuses the two (see FuseInterval).
// Frames are read in increasing order once where the cache allows.
IntervalTrackingResult TrackInterval(const FrameSource& frames, int64_t k0, const Rigid3& pose0, int64_t k1,
                                     const Rigid3& pose1, const CameraModel& camera, const PatientTwin& twin,
                                     const PropagationOptions& options, const PropagationHooks& hooks = {});

struct OpenEndResult {
  std::vector<PropagatedPose> poses;  // increasing frame order
  std::vector<TrackGapSpan> gaps;     // frames of the open end without a pose
  PropagationResult track;
};

// Tracks from keyframe `key` to `end` (before the first keyframe: end < key; after the last: end > key), one
// direction only; poses as tracked_forward/backward, the frames it gave no pose as gaps.
StatusOr<OpenEndResult> TrackOpenEnd(const FrameSource& frames, int64_t key, const Rigid3& pose,
                                                   int64_t end, const CameraModel& camera, const PatientTwin& twin,
                                                   const PropagationOptions& options,
                                                   const PropagationHooks& hooks = {});

}  // namespace twinlabel
