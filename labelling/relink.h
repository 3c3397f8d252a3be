#pragma once
// Relinking a sequence's moved files (video, calibration, twin description) as a stored, audited, undoable project
// edit: the new path goes into the project, so every command that opens the sequence (LoadSequenceContext) uses it.
// The GUI's relink action and `twinlabel relink` call the same functions.
#include <memory>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "labelling/edit_commands.h"
#include "labelling/undo_stack.h"

namespace twinlabel {

enum class RelinkTarget { kVideo, kCalibration, kTwin };
const char* RelinkTargetName(RelinkTarget target);  // "video", "calibration", "twin"

// What a relink will change, checked against what the project stored for the sequence.
struct RelinkPlan {
  SequenceRecord sequence;
  RelinkTarget target = RelinkTarget::kVideo;
  std::string before;                 // stored path (relative to the project file; "" when none)
  std::string after;                  // the new file, absolute
  CameraModel camera;                 // kCalibration: the new file's camera for the sequence's image size
  std::vector<std::string> warnings;  // differences let through by `force`, twins shared with other sequences
};

// Checks `path` for `target` of `sequence`: it must exist and load; a video must be a regular file or an image
// folder of the stored size (always refused otherwise: the calibration and labels are for that size) and frame
// count, a calibration must have the stored intrinsics, a twin the stored structure names. A frame count,
// intrinsics or structure names that differ are refused, saying why, unless `force`.
StatusOr<RelinkPlan> PrepareRelink(const ProjectStore& store, const SequenceRecord& sequence, RelinkTarget target,
                                   const std::string& path, bool force);

// The edit of a prepared relink: sets the video path of the sequence, the description path of its twin, or the
// calibration file (and camera, through CalibrationCommand); Revert restores the previous path.
class RelinkCommand : public EditCommand {
 public:
  explicit RelinkCommand(RelinkPlan plan);
  std::string Label() const override;
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;

 private:
  RelinkPlan plan_;
  std::string before_absolute_;  // the previous path as a file path (the store keeps paths relative)
  std::unique_ptr<EditCommand> calibration_;
  bool captured_ = false;
};

// PrepareRelink, then the edit applied as one step of `history` (undoable there).
[[nodiscard]] StatusOr<RelinkPlan> RelinkSequence(ProjectStore& store, UndoStack& history, int64_t sequence_id,
                                                  RelinkTarget target, const std::string& path, bool force = false);

}  // namespace twinlabel
