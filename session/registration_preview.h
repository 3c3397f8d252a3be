#pragma once
// The Register tab's work, without ImGui (so that tests drive it): contour snap of the working pose, the stereo
// cloud of a stereo sequence inside the twin's projected region, ICP of that cloud onto the twin from the working
// pose, and global registration (FPFH + RANSAC, no initial pose) of the twin onto it. Each runs as a task
// (session/task_manager.h) on copies of its inputs; the outcome carries the proposed pose for the pose preview (session/pose_preview.h) with its
// provenance and figures.
#include <memory>
#include <optional>
#include <string>

#include "assets/video_source.h"
#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"
#include "labelling/project_types.h"
#include "labelling/sequence_stereo.h"
#include "session/session.h"
#include "session/task_manager.h"
#include "tracking/contour_registration.h"
#include "tracking/stereo_cloud.h"

namespace twinlabel {

enum class RegistrationKind { kContourSnap, kStereoCloud, kCloudIcp, kGlobal, kObservedContours };
// "contour snap", "stereo cloud", "cloud ICP", "global", "register to contours".
const char* RegistrationKindName(RegistrationKind kind);

// A cloud reconstructed for one frame of one sequence (left camera frame, mm).
struct FrameCloud {
  int64_t sequence_id = 0;
  int64_t frame = -1;
  std::vector<Eigen::Vector3d> points;
  int valid_disparities = 0;
  int removed_outliers = 0;
  int mask_pixels = 0;
  bool in_drawn_region = false;  // reconstructed inside the user's region (else the twin's projected region)
  double baseline_mm = 0;
  double depth_min = 0, depth_median = 0, depth_max = 0;
  double ms = 0;
};

// Everything a registration reads, copied on the UI thread.
struct RegistrationInputs {
  RegistrationKind kind = RegistrationKind::kContourSnap;
  int64_t sequence_id = 0;
  int64_t frame = -1;
  Rigid3 start;                               // the working pose (cam_from_twin, mm)
  std::shared_ptr<VideoSource> video;         // the session's (thread-safe) left video
  CameraModel camera;                         // the sequence's camera (raw, with distortion)
  std::shared_ptr<const PatientTwin> twin;
  std::optional<SequenceStereo> stereo;       // kStereoCloud
  cv::Mat roi;                                // kStereoCloud: CV_8U raw-left mask drawn by the user (empty: the
                                              // twin's projected region at `start`, dilated)
  std::shared_ptr<const FrameCloud> cloud;    // kCloudIcp, kGlobal: a cloud of the same frame
  std::vector<StructureContour> contours;     // kObservedContours: the frame's observed contours (raw px)
  double contour_edge_weight = 0.0;           // kObservedContours: > 0 also pulls the twin's silhouette onto the
                                              // frame's edges (`register contours --edge-weight W`; needs the video)
};

struct RegistrationOutcome {
  RegistrationKind kind = RegistrationKind::kContourSnap;
  int64_t sequence_id = 0;
  int64_t frame = -1;
  Rigid3 start;
  Status status;                              // failure: the message for the user
  std::optional<Rigid3> cam_from_twin;        // the proposed pose (not for kStereoCloud)
  PoseSource provenance = PoseSource::kManual;
  std::string owner;                          // shown in the preview bar
  std::string figures;                        // for the preview bar and the panel (lines)
  std::string doubt;                          // why the answer is doubtful (empty: not); accepting it needs a
                                              // confirming click (session/pose_preview.h)
  std::shared_ptr<const FrameCloud> cloud;    // kStereoCloud
  double ms = 0;                              // wall time of the worker
};

// The inputs for the session's current frame and working pose (copies: the twin, the camera, the frame's observed
// contours; the shared video).
RegistrationInputs MakeRegistrationInputs(const Session& session, RegistrationKind kind,
                                          const std::optional<SequenceStereo>& stereo,
                                          std::shared_ptr<const FrameCloud> cloud);

// Why the inputs cannot run (empty when they can), e.g. "the sequence has no right view".
std::string RegistrationRefusal(const RegistrationInputs& in);

// Runs one registration (blocking; call it on a worker). Never throws.
RegistrationOutcome RunRegistration(const RegistrationInputs& in);

// Why a registration's answer is doubtful, empty when it is not: it did not converge, or it matched under half of
// the points it tried (matched of sampled; sampled <= 0: not counted).
std::string RegistrationDoubt(bool converged, double matched, double sampled);

// A registration started as a task: its handle (Jobs tab entry "register: <kind>", cancel) and its outcome, which
// holds the result once handle.job->IsFinished() (a cancelled run leaves it empty).
struct RegistrationTask {
  TaskHandle handle;
  std::shared_ptr<std::optional<RegistrationOutcome>> outcome;
  bool finished() const { return handle.job && handle.job->IsFinished(); }
};
// RunRegistration as a task of `tasks`.
RegistrationTask StartRegistration(TaskManager& tasks, RegistrationInputs in);

}  // namespace twinlabel
