#pragma once
// Plain records of the project document (the rows of the .twinlabel store). Poses are cam_from_twin (OpenCV
// camera frame, mm); frame numbers are 0-based decoded frame indices; times are ISO 8601 UTC strings.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

// Where a stored pose came from. The integer values are stored in the database: never renumber.
enum class PoseSource {
  kManual = 0,             // an expert's pose (keyframes)
  kTrackedForward = 1,
  kTrackedBackward = 2,
  kFused = 3,              // blend of forward and backward tracks
  kInterpolated = 4,
  kRegisteredIcp = 5,
  kRegisteredLearned = 6,
  kImported = 7,           // read from a pose-track JSON
};
inline constexpr int kNumPoseSources = 8;

// "manual", "tracked_forward", "tracked_backward", "fused", "interpolated", "registered_icp",
// "registered_learned", "imported".
const char* PoseSourceName(PoseSource source);
std::optional<PoseSource> PoseSourceFromName(const std::string& name);

// Surgical phase tag of a keyframe (partial nephrectomy workflow).
enum class SurgicalPhase {
  kNone = 0,
  kKidneyExposure = 1,
  kVascularDissection = 2,
  kTumourIdentification = 3,
  kTumourResection = 4,
  kReconstruction = 5,
};
// "", "kidney_exposure", "vascular_dissection", "tumour_identification", "tumour_resection", "reconstruction".
const char* SurgicalPhaseName(SurgicalPhase phase);
std::optional<SurgicalPhase> SurgicalPhaseFromName(const std::string& name);

// Review state of an anomaly flag.
enum class ReviewState { kOpen = 0, kAccepted = 1, kFixed = 2, kExcluded = 3 };
// "open", "accepted", "fixed", "excluded".
const char* ReviewStateName(ReviewState state);
std::optional<ReviewState> ReviewStateFromName(const std::string& name);

// One recorded video of a patient. Paths are stored relative to the project file's folder.
struct SequenceRecord {
  int64_t id = 0;                 // assigned by the store
  std::string name;               // unique in the project; default: the video file's stem
  std::string video_path;         // relative to the project folder
  std::string calibration_path;   // relative to the project folder; may be empty
  int64_t twin_id = 0;            // 0 = none
  std::string patient_id;
  std::string side;               // "left", "right" or "" (kidney side)
  double fps = 0.0;
  int64_t frame_count = 0;
  int width = 0;
  int height = 0;
  // Intrinsics of the video's camera (pixels, OpenCV distortion order), copied from the calibration at import.
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> dist;
  std::string created_at;
};

// The right view of a stereo sequence (schema v3): the sequence's video is the left view; the right view is a second
// video of the same frame count and size (layout "two-files"). The stereo calibration (left = the sequence's camera,
// right camera, R, T = right_from_left in mm) is calibration_path, or the sequence's own calibration when empty.
struct SequenceStereoRecord {
  int64_t sequence_id = 0;
  std::string layout = "two-files";   // assets/stereo_frames.h names; projects hold "two-files" only for now
  std::string right_video_path;       // relative to the project folder
  std::string calibration_path;       // relative to the project folder; empty = the sequence's calibration
};

// Display and identity of one structure of a twin (the mesh itself stays in its file).
struct TwinStructureRecord {
  std::string name;
  StructureRole role = StructureRole::kOther;
  std::string file;               // as written in the twin description (relative to it)
  Eigen::Vector3f color = Eigen::Vector3f(0.8f, 0.3f, 0.3f);  // RGB 0-1
  float opacity = 1.0f;
  bool visible = true;
};

// A patient twin used by sequences: its description file and structures.
struct TwinRecord {
  int64_t id = 0;
  std::string name;
  std::string description_path;   // twin.json, mesh folder or mesh file, relative to the project folder
  std::vector<TwinStructureRecord> structures;
  std::optional<Rigid3> prototype_from_twin;
};

// An expert's pose of one frame.
struct KeyframeRecord {
  int64_t sequence_id = 0;
  int64_t frame = 0;
  Rigid3 cam_from_twin;
  PoseSource source = PoseSource::kManual;  // kManual, kImported or an accepted registration
  std::string author;
  std::string created_at;   // kept from the first write when empty
  std::string modified_at;  // set by the store on every write
  std::string note;
  SurgicalPhase phase = SurgicalPhase::kNone;
};

// Quality figures of a computed pose. NaN (or -1 for inliers) means "not measured" and is stored as NULL.
struct PoseQuality {
  int64_t inliers = -1;
  double inlier_ratio = std::numeric_limits<double>::quiet_NaN();     // 0..1
  double reprojection_px = std::numeric_limits<double>::quiet_NaN();  // median, undistorted pixels
  double visible_fraction = std::numeric_limits<double>::quiet_NaN(); // 0..1 of the twin in the image
  double confidence = std::numeric_limits<double>::quiet_NaN();       // 0..1
  // Fused frames: forward vs backward track after drift correction (mm at the twin's radius); NaN otherwise.
  double disagreement_mm = std::numeric_limits<double>::quiet_NaN();
  // The pose was found by re-acquisition after a loss (matching against the view database), not tracked from the
  // previous frame.
  bool reacquired = false;
};

// A computed (tracked, fused, registered, imported ...) pose of one frame.
struct FramePose {
  int64_t frame = 0;
  Rigid3 cam_from_twin;
  PoseSource source = PoseSource::kFused;
  PoseQuality quality;
};

// Where the track of one keyframe interval arrives at the keyframe it runs to: the forward track from the
// previous keyframe (from_keyframe < keyframe) or the backward track from the next (from_keyframe > keyframe).
// residual_mm: PoseDifferenceMm between the arrival and the keyframe's pose when tracked.
struct TrackArrival {
  int64_t keyframe = 0;
  int64_t from_keyframe = 0;
  Rigid3 cam_from_twin;
  double residual_mm = 0.0;
};

// A span of frames tracking gave no pose, inclusive, with why: "no_content" (black or blank frames: nothing to
// see), "not_found" (the organ was lost and not re-acquired: out of view, occluded, smoke) or "unreached" (the
// span lies beyond where an open-end track stopped).
struct TrackGap {
  int64_t first = 0;
  int64_t last = 0;
  std::string reason;
};

// A flagged frame range of a sequence (see labelling/anomaly_detection.h for the types).
struct AnomalyRecord {
  int64_t id = 0;            // assigned by the store
  int64_t sequence_id = 0;
  std::string type;          // e.g. "abrupt_translation"
  int64_t first = 0;         // first frame, inclusive
  int64_t last = 0;          // last frame, inclusive
  double severity = 0.0;     // worst value / threshold (>= 1 when flagged)
  double value = 0.0;        // worst value, in the unit of the check
  ReviewState review = ReviewState::kOpen;
  std::string note;
  std::string author;        // who last reviewed (or who ran the check)
  std::string created_at;
  std::string modified_at;
  // Digest of the poses under the flag when it was last reviewed (empty: never reviewed, or not recorded).
  std::string reviewed_digest;
};

// One row of the append-only audit log. before/after are JSON documents ("null" when absent).
struct AuditEntry {
  int64_t id = 0;
  std::string author;
  std::string action;        // e.g. "set_keyframe", "undo:set_keyframe", "write_frame_poses"
  std::string target;        // e.g. "sequence 1 frame 300"
  std::string time;          // ISO 8601 UTC
  std::string before_json;
  std::string after_json;
};

// Per-sequence counts for `twinlabel info`.
struct SequenceSummary {
  SequenceRecord sequence;
  int64_t num_keyframes = 0;
  int64_t num_posed_frames = 0;                 // rows in the per-frame pose table
  std::vector<int64_t> posed_frames_by_source;  // kNumPoseSources counts, indexed by PoseSource
  int64_t num_anomalies = 0;
  int64_t num_open_anomalies = 0;
};

}  // namespace twinlabel
