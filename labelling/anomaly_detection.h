#pragma once
// Anomaly detectors over one sequence's per-frame poses: what would poison a training set. Pure functions of the
// samples and options; the store layer persists their flags and review states.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "tracking/frame_content.h"

namespace twinlabel {

// One frame's pose as stored, before any validation: R and t may be degenerate (that is what is checked).
struct PoseSample {
  int64_t frame = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // cam_from_twin rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // cam_from_twin translation (mm)
  bool is_keyframe = false;
  bool is_tracked = false;                          // came from tracking (quality figures meaningful)
  // Tracking quality; negative = unknown.
  double inliers = -1;
  double reprojection_px = -1;
  double visible_fraction = -1;
  // Separate forward and backward tracks at this frame, when both exist (for the disagreement check). At a
  // keyframe: where the forward track from the previous keyframe and the backward track from the next arrive.
  std::optional<Eigen::Matrix3d> forward_R, backward_R;
  std::optional<Eigen::Vector3d> forward_t, backward_t;
  // The fused frame's forward/backward disagreement as stored (mm at the twin's radius); negative = unknown.
  // Used when the separate tracks are not at hand.
  double disagreement_mm = -1;
  // The pose was bridged by interpolation (no evidence in its own image) and its confidence (NaN = unknown).
  bool is_interpolated = false;
  double confidence = std::numeric_limits<double>::quiet_NaN();
};

enum class AnomalyType {
  kDegenerate,        // NaN/inf values or a rotation that is not orthonormal
  kAbruptTranslation, // frame-to-frame translation beyond the robust spread and caps
  kAbruptRotation,    // frame-to-frame rotation beyond the robust spread and caps
  kBehindCamera,      // twin centroid at z <= 0
  kDepthOutOfRange,   // centroid depth outside [min_depth_mm, max_depth_mm]
  kOutsideImage,      // centroid projects outside the image with margin
  kOutsideBox,        // centroid outside the configured workspace box
  kWeakTracking,      // few inliers, high reprojection error or small visible fraction
  kTrackDisagreement, // forward and backward tracks disagree
  kKeyframeMismatch,  // a keyframe inconsistent with both neighbouring tracks
  kGap,               // frames without a pose inside a labelled range
  // Frame evidence: what the image itself shows, measured by decoding the video (no pose needed) ...
  kBlackFrames,       // almost every pixel dark (scope out, dropped feed)
  kBlankFrames,       // near-uniform image at any level (out of body, lens on tissue or gauze)
  kOverexposed,       // a large share of saturated pixels
  kUnderexposed,      // much darker than the sequence's median frame, but not black
  kBlurred,           // sharpness far below the sequence's median
  kSmoke,             // dense haze: low contrast and low sharpness against the sequence's medians
  kDuplicatedFrames,  // the recorder repeated the previous frame (frame difference ~0)
  kSceneCut,          // a jump in appearance from the previous frame
  // ... and what tracking stored about its poses.
  kInterpolatedSpan,  // a run of interpolated poses longer than the limit
  kTrackingGap,       // a span tracking gave no pose (stored in track_gaps, with its reason)
  kLowConfidence,     // a run of tracked poses under the confidence threshold
};

// Stable names used in the store and in `twinlabel check --json`: "degenerate", "abrupt_translation", ...
const char* AnomalyTypeName(AnomalyType type);
std::optional<AnomalyType> AnomalyTypeFromName(const std::string& name);
// Readable label for the UI ("black frames", "interpolated span"); the stable name for unknown types.
std::string AnomalyTypeLabel(const std::string& name);
// One sentence on what the flag means and its default rule, for the Review tab's legend and tooltips.
const char* AnomalyTypeDescription(const std::string& name);
// Every type in display order.
std::vector<AnomalyType> AllAnomalyTypes();
// The types measured from the decoded video (need no pose): black, blank, exposure, blur, smoke, duplicates, cuts.
bool IsFrameContentAnomaly(AnomalyType type);

struct AnomalyFlag {
  AnomalyType type;
  int64_t first = 0;   // first flagged frame
  int64_t last = 0;    // last flagged frame (inclusive)
  double severity = 0; // worst value / its threshold (>= 1); 1e6 for degenerate or behind-camera values
  double value = 0;    // worst value in the range, in the unit of the check (mm, degrees, px, count, frames)
};

struct AnomalyOptions {
  // Abrupt change: flag a step when it exceeds median + k * 1.4826 * MAD of the sequence's steps AND the floor,
  // or exceeds the absolute cap regardless of the spread.
  double robust_k = 8.0;
  double translation_floor_mm = 1.5;    // steps below this are never "abrupt" by the relative rule
  double rotation_floor_deg = 1.0;
  double translation_cap_mm = 15.0;     // steps above this are always flagged
  double rotation_cap_deg = 8.0;
  // Workspace.
  double min_depth_mm = 20.0;
  double max_depth_mm = 600.0;
  double image_margin = 0.25;           // fraction of width/height allowed outside the image for the centroid
  std::optional<Eigen::Vector3d> box_min, box_max;  // camera-frame workspace box (mm), optional
  // Weak tracking (tracked frames only).
  double min_inliers = 12;
  double max_reprojection_px = 3.0;
  double min_visible_fraction = 0.15;
  // Forward/backward disagreement.
  double disagreement_mm = 5.0;
  double disagreement_deg = 3.0;
  // Keyframe mismatch: the keyframe differs from the tracked poses just before and just after it by more than this.
  double keyframe_mismatch_mm = 6.0;
  double keyframe_mismatch_deg = 4.0;
  // Rotation is orthonormal when |R^T R - I| (max abs entry) and |det R - 1| stay under this.
  double orthonormal_tolerance = 1e-4;
  // Consecutive flagged frames closer than this merge into one range (frame-content flags use exact runs).
  int64_t merge_gap_frames = 2;

  // Frame content (labelling/frame_evidence.h), from the video decoded in grey. Black and blank use the tracker's
  // own rule (content.black_dark_fraction, content.blank_contrast); the rest is relative to the sequence's medians
  // over its content frames (neither black nor blank), since absolute levels differ from scope to scope.
  FrameContentOptions content;
  double overexposed_fraction = 0.25;    // share of pixels >= content.bright_level ...
  double overexposed_margin = 0.15;      // ... and this much above the sequence's median share
  double underexposed_ratio = 0.4;       // mean grey under this x the median mean (not black)
  double blur_sharpness_ratio = 0.35;    // sharpness under this x the median sharpness
  double smoke_contrast_ratio = 0.55;    // smoke: contrast under this x the median contrast ...
  double smoke_sharpness_ratio = 0.6;    // ... and sharpness under this x the median sharpness
  double duplicate_difference = 0.15;    // mean absolute grey difference (levels) to the previous frame at or below
  double scene_cut_k = 10.0;             // cut: difference above median + k * 1.4826 * MAD of the differences ...
  double scene_cut_min_difference = 25;  // ... and above this many grey levels
  // Pose evidence.
  double interpolated_span_s = 0.25;     // longest run of interpolated poses (s of the sequence's fps) not flagged
  double low_confidence = 0.2;           // tracked poses with a measured confidence under this ...
  double low_confidence_frames = 3;      // ... in a run of at least this many frames
  bool Check() const;
};

// Runs every detector. Samples must be sorted by frame (it sorts a copy otherwise). twin_centroid is in the twin
// frame (mm); camera gives the image for the outside-image check.
std::vector<AnomalyFlag> DetectAnomalies(std::vector<PoseSample> samples, const Eigen::Vector3d& twin_centroid,
                                         const CameraModel& camera, const AnomalyOptions& options = {});

}  // namespace twinlabel
