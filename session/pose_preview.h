#pragma once
// A proposed pose shown beside the working one: any registration (learned network, ICP, stereo, contour snap) puts
// its result here, the viewport draws it as a ghost contour in its own colour over the frame (ui/pose_preview_bar.h;
// the working pose's overlay stays as it is), and a small bar under the image offers "Accept as keyframe" (stored with the preview's
// provenance, one undo step), "Use as start" (becomes the working pose, one undo step) and "Discard".
//
// How a panel sets a preview (UI thread, e.g. when its worker's result arrived):
//   ShowPosePreview(app.preview, *app.session, result_cam_from_twin, "icp", PoseSource::kRegisteredIcp,
//                   "rmse 0.8 mm, fitness 0.93");
// A preview belongs to the frame and sequence that were current when it was set; it is drawn only there. Calling
// ShowPosePreview again replaces it (same owner or not); ClearPosePreview(app.preview) removes it, and a panel
// can test app.preview.owner to clear only its own.
//
// A doubtful preview (a registration that did not converge or matched under half of its points: `doubt` says
// why) is shown as such, and "Accept as keyframe" needs a confirming second click (ConfirmPosePreviewDoubt).
#include <cstdint>
#include <string>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "labelling/project_types.h"
#include "session/session.h"

namespace twinlabel {

struct PosePreview {
  bool active = false;
  Rigid3 cam_from_twin;                             // the proposed pose (mm)
  std::string owner;                                // who set it, shown in the bar: "learned", "icp", ...
  PoseSource provenance = PoseSource::kManual;      // stored with the keyframe on "Accept as keyframe"
  int64_t sequence_id = 0;                          // the sequence and frame it was computed for
  int64_t frame = -1;
  std::string figures;                              // quality figures shown in the bar (a line or two)
  std::string doubt;                                // why the proposal is doubtful (empty: it is not)
  bool doubt_confirmed = false;                     // the user clicked once to accept it anyway
  uint64_t serial = 0;                              // bumped by every ShowPosePreview (the ghost's render cache)
};

// Sets the preview for the session's current frame and sequence, replacing any previous one.
void ShowPosePreview(PosePreview& preview, const Session& session, const Rigid3& cam_from_twin,
                     const std::string& owner, PoseSource provenance, const std::string& figures = "",
                     const std::string& doubt = "");
// As above for an explicit frame (a worker's result for a frame the user may have left since).
void ShowPosePreviewAt(PosePreview& preview, int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                       const std::string& owner, PoseSource provenance, const std::string& figures = "",
                       const std::string& doubt = "");
void ClearPosePreview(PosePreview& preview);
// True when the preview is active and belongs to the session's current frame and sequence.
bool PosePreviewApplies(const PosePreview& preview, const Session& session);
// The first click on "Accept" of a doubtful preview: the next accept stores it.
void ConfirmPosePreviewDoubt(PosePreview& preview);
// Stores the preview as the keyframe of the current frame with its provenance (Session::SetKeyframePose, one
// undo step) and clears it. Fails, keeping it, when it belongs to another frame or sequence, or when it is
// doubtful and not confirmed.
Status AcceptPosePreviewAsKeyframe(PosePreview& preview, Session& session);
// Makes the preview the working pose (Session::SetPose: a draft, or the keyframe's new pose; one undo step) and
// clears it. Fails, keeping it, when it belongs to another frame or sequence.
Status UsePosePreviewAsStart(PosePreview& preview, Session& session);

}  // namespace twinlabel
