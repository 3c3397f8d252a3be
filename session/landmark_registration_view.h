#pragma once
// The Landmarks tab's work, without ImGui (so that tests drive it): pairs of a twin surface point and its image
// side, picked by the expert on one frame, solved as soon as there are enough of them into a proposed
// cam_from_twin for the pose preview (session/pose_preview.h), with error figures.
//  - 2D-3D: the image side is a pixel of the undistorted (pinhole) image; PnP (RegisterPixelPoints), >= 4 pairs.
//  - 3D-3D: the image side is the stereo cloud point (left camera frame, mm) whose projection is nearest the click;
//    Kabsch (RegisterPointPairs), >= 3 pairs. Needs the Register tab's cloud of the same frame.
// Figures: per-pair residuals (px or mm) and their RMS (FRE for 3D-3D), and, when the frame has a label (its
// keyframe, else its stored pose), TRE and reprojection error of targets (the twin's structure centroids) and the
// mean mesh-vertex error of the proposed pose against the label.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "labelling/project_types.h"
#include "session/pose_preview.h"
#include "session/session.h"

namespace twinlabel {

struct FrameCloud;  // session/registration_preview.h

enum class LandmarkMode {
  kPixel,  // 2D-3D: twin point <-> image pixel, PnP
  kPoint,  // 3D-3D: twin point <-> stereo cloud point, Kabsch
};
// "2D-3D (PnP)", "3D-3D (Kabsch)".
const char* LandmarkModeName(LandmarkMode mode);
// Pairs a mode needs before it solves: 4 for PnP, 3 for Kabsch.
size_t MinLandmarkPairs(LandmarkMode mode);

// The owner and provenance of the landmark preview. There is no landmark PoseSource in the schema: the closest is
// registered_icp (a pose computed by a point registration solver from the pairs, not aligned by hand).
inline constexpr const char* kLandmarkOwner = "landmarks";
inline constexpr PoseSource kLandmarkProvenance = PoseSource::kRegisteredIcp;

// One pair: a twin point and where the expert says it is on the frame.
struct LandmarkPair {
  Eigen::Vector3d point_in_twin = Eigen::Vector3d::Zero();  // mm, twin frame
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();          // pinhole pixel: the click (2D-3D), the cloud point's
                                                            // projection (3D-3D)
  bool has_pixel = false;                                   // the image side is set (the pair is complete)
  Eigen::Vector3d point_in_cam = Eigen::Vector3d::Zero();   // 3D-3D: the stereo cloud point (mm, camera frame)
};

// A target point of the twin (a structure's centroid) and how far the proposed pose puts it from the label's.
struct LandmarkTargetError {
  std::string name;
  Eigen::Vector3d point_in_twin = Eigen::Vector3d::Zero();
  double tre_mm = 0;            // |proposed * p - label * p|
  double reprojection_px = 0;   // distance of the two projections (pinhole K); NaN when one is behind the camera
};

// A solved set of pairs: the proposed pose and its figures.
struct LandmarkSolution {
  LandmarkMode mode = LandmarkMode::kPixel;
  int64_t sequence_id = 0;
  int64_t frame = -1;
  Rigid3 cam_from_twin;
  std::vector<double> residuals;  // per pair of LandmarkState::pairs (complete ones; NaN for an incomplete one):
                                  // reprojection px (2D-3D) or |cam_from_twin * twin point - cloud point| mm
  double rms = 0;                 // RMS of the residuals: FRE (mm) for 3D-3D, RMS reprojection (px) for 2D-3D
  double max_residual = 0;
  int pairs = 0;                  // complete pairs used
  // Against the frame's label, when it has one.
  std::optional<Rigid3> label;
  std::string label_source;       // "manual", "fused", ...
  std::vector<LandmarkTargetError> targets;
  double tre_mean_mm = 0, tre_max_mm = 0;
  double target_reprojection_mean_px = 0, target_reprojection_max_px = 0;
  double mesh_vertex_error_mm = 0;  // mean over the parenchyma's vertices (all structures' when it has none)
  std::string figures;              // a line for the preview bar
};

// The Landmarks tab's state (AppState::landmarks). Pair edits are UI-only (not undoable, not stored).
struct LandmarkState {
  bool active = false;
  LandmarkMode mode = LandmarkMode::kPixel;
  std::vector<LandmarkPair> pairs;
  int64_t sequence_id = 0;  // the frame the pairs were picked on (set by the first pair)
  int64_t frame = -1;
  std::optional<LandmarkSolution> solution;  // for the current pairs, when they solve
  std::string solve_error;                   // why they do not (empty when they do or are too few)
  std::string message;                       // the last click's outcome or the next step
  // Whether the session's sequence has a right view (looked up once per project and sequence).
  std::string stereo_key;
  bool has_stereo = false;
  std::string stereo_why;  // why 3D-3D is unavailable
};

// The unit of a mode's residuals: "px" or "mm".
const char* LandmarkResidualUnit(LandmarkMode mode);
// The residual at which the colour map is fully red: 8 px (2D-3D) or 4 mm (3D-3D); 0 is green.
double LandmarkResidualScale(LandmarkMode mode);

// Targets for TRE: the centroid of each non-empty structure of the twin (tumour, vessels, parenchyma ...).
std::vector<LandmarkTargetError> LandmarkTargets(const PatientTwin& twin);
// The label a proposed pose of a frame is compared with: its keyframe, else its stored (tracked) pose; the source
// name goes to *source.
std::optional<Rigid3> FrameLabel(const Session& session, int64_t frame, std::string* source = nullptr);

// Looks up (once per project and sequence) whether the session's sequence has a usable right view.
void RefreshLandmarkStereo(LandmarkState& lm, Session& session);
// Switches the mode; pairs of the other mode are cleared (their image sides differ). 3D-3D is refused, with the
// reason, without a right view.
Status SetLandmarkMode(LandmarkState& lm, LandmarkMode mode);

// A stereo cloud point picked for a click.
struct CloudPick {
  size_t index = 0;
  Eigen::Vector3d point_in_cam = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // its pinhole projection
  double distance_px = 0;                           // from the click
};
// The cloud point whose pinhole projection (K) is nearest the pixel, within max_px (the nearer to the camera on a
// tie). Refused, saying what to do, without a cloud, with a cloud of another frame or sequence, or with no point
// near the click.
StatusOr<CloudPick> PickCloudPoint(const FrameCloud* cloud, int64_t sequence_id, int64_t frame,
                                   const Eigen::Matrix3d& K, const Eigen::Vector2d& pixel, double max_px = 4.0);

// Starts a pair at a twin point (the last pair, when still without its image side, has its twin point replaced).
// Refused when the existing pairs belong to another frame or sequence.
Status BeginLandmarkPair(LandmarkState& lm, const Session& session, const Eigen::Vector3d& point_in_twin);
// Sets the image side of the last pair from a pinhole pixel of the current frame: the pixel itself (2D-3D), or the
// stereo cloud point picked there (3D-3D; cloud may be null: refused). Re-solves.
Status CompleteLandmarkPair(LandmarkState& lm, const Session& session, const Eigen::Vector2d& pixel,
                            const FrameCloud* cloud);
// Removes pair i and re-solves.
void RemoveLandmarkPair(LandmarkState& lm, const Session& session, size_t i);
// Removes the complete pair with the largest residual of the current solution and re-solves (a misplaced click, or
// on the stereo cloud a patch of wrong disparities); false when there is no solution.
bool RemoveWorstLandmarkPair(LandmarkState& lm, const Session& session);
// Removes every pair (keeps the mode and whether landmark mode is on).
void ClearLandmarkPairs(LandmarkState& lm);
// Complete pairs of the state.
int CompleteLandmarkPairs(const LandmarkState& lm);

// Solves the complete pairs (too few: fails saying how many are missing) and computes the figures against the
// label of the pairs' frame.
StatusOr<LandmarkSolution> SolveLandmarks(const LandmarkState& lm, const Session& session);
// SolveLandmarks into lm.solution / lm.solve_error.
void ResolveLandmarks(LandmarkState& lm, const Session& session);
// Recomputes the figures against the label when the label of the solution's frame changed since (a keyframe was
// accepted, set or removed, or the frame was re-tracked); true when it did. Cheap when nothing changed: call it once
// per UI frame.
bool RefreshLandmarkLabel(LandmarkState& lm, const Session& session);
// Shows lm.solution as the pose preview (owner "landmarks", for the pairs' frame), or clears the landmark preview
// when there is none; another owner's preview is left alone when there is nothing to show.
void RefreshLandmarkPreview(PosePreview& preview, const LandmarkState& lm);

}  // namespace twinlabel
