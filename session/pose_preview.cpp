#include "session/pose_preview.h"

#include <algorithm>
#include <cmath>


namespace twinlabel {
namespace {

std::string FrameRefusal(const PosePreview& preview, const Session& session) {
  if (!preview.active) return "no preview to use";
  if (preview.sequence_id != session.sequence().id) return "the preview belongs to another sequence";
  return "the preview is for frame " + std::to_string(preview.frame) + ": go there to use it";
}

}  // namespace

void ShowPosePreviewAt(PosePreview& preview, int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin,
                       const std::string& owner, PoseSource provenance, const std::string& figures,
                       const std::string& doubt) {
  const uint64_t serial = preview.serial + 1;
  preview = PosePreview();
  preview.active = true;
  preview.cam_from_twin = cam_from_twin;
  preview.owner = owner;
  preview.provenance = provenance;
  preview.sequence_id = sequence_id;
  preview.frame = frame;
  preview.figures = figures;
  preview.doubt = doubt;
  preview.serial = serial;
}

void ShowPosePreview(PosePreview& preview, const Session& session, const Rigid3& cam_from_twin,
                     const std::string& owner, PoseSource provenance, const std::string& figures,
                     const std::string& doubt) {
  ShowPosePreviewAt(preview, session.sequence().id, session.frame(), cam_from_twin, owner, provenance, figures,
                    doubt);
}

void ConfirmPosePreviewDoubt(PosePreview& preview) { preview.doubt_confirmed = true; }

void ClearPosePreview(PosePreview& preview) {
  preview.active = false;
  ++preview.serial;
}

bool PosePreviewApplies(const PosePreview& preview, const Session& session) {
  return preview.active && preview.sequence_id == session.sequence().id && preview.frame == session.frame();
}

Status AcceptPosePreviewAsKeyframe(PosePreview& preview, Session& session) {
  if (!PosePreviewApplies(preview, session)) return Status::Error(FrameRefusal(preview, session));
  if (!preview.doubt.empty() && !preview.doubt_confirmed)
    return Status::Error("the " + preview.owner + " proposal is doubtful (" + preview.doubt +
                         "): confirm to store it anyway");
  const bool replacing = session.keyframes().count(session.frame()) > 0;
  const std::string label = std::string(replacing ? "replace keyframe " : "add keyframe ") +
                            std::to_string(session.frame()) + " from " + preview.owner;
  Status s = session.SetKeyframePose(preview.cam_from_twin, preview.provenance, label);
  if (s.ok()) ClearPosePreview(preview);
  return s;
}

Status UsePosePreviewAsStart(PosePreview& preview, Session& session) {
  if (!PosePreviewApplies(preview, session)) return Status::Error(FrameRefusal(preview, session));
  Status s = session.SetPose(preview.cam_from_twin, "start from " + preview.owner + " pose");
  if (s.ok()) ClearPosePreview(preview);
  return s;
}

}  // namespace twinlabel
