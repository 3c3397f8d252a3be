#pragma once
// Anomaly detectors over one sequence's per-frame poses: what would poison a training set. Pure functions of the
// samples and options; the store layer persists their flags and review states.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_model.h"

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
};

// Stable names used in the store and in `twinlabel check --json`: "degenerate", "abrupt_translation", ...
const char* AnomalyTypeName(AnomalyType type);
std::optional<AnomalyType> AnomalyTypeFromName(const std::string& name);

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
  // Consecutive flagged frames closer than this merge into one range.
  int64_t merge_gap_frames = 2;
  bool Check() const;
};

// Runs every detector. Samples must be sorted by frame (it sorts a copy otherwise). twin_centroid is in the twin
// frame (mm); camera gives the image for the outside-image check.
std::vector<AnomalyFlag> DetectAnomalies(std::vector<PoseSample> samples, const Eigen::Vector3d& twin_centroid,
                                         const CameraModel& camera, const AnomalyOptions& options = {});

}  // namespace twinlabel
