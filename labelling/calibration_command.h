#pragma once
// Replacing a sequence's intrinsics (e.g. an estimated pinhole guess by a real calibration) as one undoable edit,
// and how far that moves the keyframes' overlays (same cam_from_twin, old K against new K).
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/twin.h"
#include "labelling/edit_commands.h"

namespace twinlabel {

// How far one keyframe's overlay moves: the twin's vertices projected with the old and the new camera (pixels).
struct OverlayMotion {
  int64_t frame = 0;
  double mean_px = 0.0;
  double max_px = 0.0;
  int64_t points = 0;  // vertices in front of both cameras and compared
};

// Projected displacement of up to max_points twin vertices (evenly strided) per keyframe pose, before -> after.
std::vector<OverlayMotion> MeasureOverlayMotion(const PatientTwin& twin, const std::vector<KeyframeRecord>& keyframes,
                                                const CameraModel& before, const CameraModel& after,
                                                size_t max_points = 5000);

// Sets a sequence's calibration file and camera, and its estimated-intrinsics mark (project setting
// sequence.<id>.calibration; "" = calibrated), in one store transaction. The first Apply records the previous
// state, which Revert restores.
class CalibrationCommand : public EditCommand {
 public:
  // `calibration_path` as the user gave it (absolute or cwd-relative; empty = none); `camera` for the sequence's
  // image size.
  CalibrationCommand(int64_t sequence_id, std::string calibration_path, CameraModel camera, std::string mark = "");
  std::string Label() const override { return "Set calibration"; }
  Status Apply(ProjectStore& store) override;
  Status Revert(ProjectStore& store) override;

 private:
  struct State {
    std::string calibration_path;  // absolute, cwd-relative or empty
    CameraModel camera;
    std::string mark;
  };
  static Status Write(ProjectStore& store, int64_t sequence_id, const State& state);

  int64_t sequence_id_;
  State after_;
  State before_;
  bool captured_ = false;
};

// Everything `twinlabel calib set` needs: the calibration read and fitted to the sequence's video size (a pure
// resize is scaled, another size refused), the previous camera and mark, and the keyframes' overlay motion (empty,
// with a warning, when the twin cannot be loaded).
struct CalibrationChange {
  SequenceRecord sequence;
  CameraModel before;
  CameraModel after;
  std::string mark_before;
  std::vector<std::string> warnings;
  std::vector<OverlayMotion> keyframes;
};
StatusOr<CalibrationChange> PrepareCalibrationChange(const ProjectStore& store, const SequenceRecord& sequence,
                                                     const std::string& calibration_path);

}  // namespace twinlabel
