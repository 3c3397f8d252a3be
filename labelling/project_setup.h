#pragma once
// Adding a recorded video to a project from files on disk (what `twinlabel new` and the GUI's "Add sequence"
// call): reads the video's frame count, fps and size, the calibration's intrinsics and the twin's structures.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

struct AddSequenceOptions {
  std::string video_path;        // video file or image folder (required)
  std::string calibration_path;  // OpenCV YAML/XML or another supported calibration (or fov_deg)
  std::string twin_path;         // *.twin.json, mesh folder or mesh file (required)
  std::string name;              // sequence name; empty: the video's stem
  std::string patient_id;
  std::string side;              // "left", "right" or ""
  // (Last, so that existing aggregate initialisers keep their meaning.)
  // Uncalibrated video: a pinhole guess from this horizontal field of view (degrees), stored as *estimated*.
  // Exactly one of calibration_path and fov_deg (> 0) is given.
  double fov_deg = 0.0;
  // The twin.json is the user's own: its structure files may be absolute or climb out with "..". Remembered for
  // the twin (project setting twin.<id>.allow_outside_paths) so that later commands load it the same way.
  bool allow_outside_paths = false;
  bool Check() const {
    return !video_path.empty() && !twin_path.empty() && (calibration_path.empty() != (fov_deg <= 0.0));
  }
};

struct AddSequenceResult {
  SequenceRecord sequence;
  TwinRecord twin;
  bool twin_reused = false;      // the project already had this twin description
  std::vector<std::string> warnings;  // e.g. the calibration was scaled to the video's size, twin import doubts
  std::string calibration_mark;  // "" (calibrated) or "estimated:fov=<deg>"
};

// Reads the three files, then adds the twin (unless the project already has one with the same description path)
// and the sequence. Fails without writing when a file cannot be read, the video is already in the project or the
// calibration is for another resolution (a pure resize of the video is scaled, with a warning).
StatusOr<AddSequenceResult> AddSequenceFromFiles(ProjectStore& store, const AddSequenceOptions& options);

// A pinhole guess for a video without calibration: fx = fy = (width/2) / tan(fov/2) from the horizontal field of
// view (degrees, in (0, 180)), principal point at the image centre ((width-1)/2, (height-1)/2: pixel centres are
// integers), no distortion.
StatusOr<CameraModel> EstimatedCamera(int width, int height, double horizontal_fov_deg);

// The project setting that marks a sequence's intrinsics as estimated: "sequence.<id>.calibration", value
// "estimated:fov=<deg>"; absent or "" means calibrated.
std::string CalibrationSettingKey(int64_t sequence_id);
// The mark of a sequence ("" when calibrated).
StatusOr<std::string> SequenceCalibrationMark(const ProjectStore& store, int64_t sequence_id);
// For export manifests: {"<sequence name>": "calibration" or "estimated:fov=<deg>"}.
nlohmann::json IntrinsicsSources(const ProjectStore& store, const std::vector<SequenceRecord>& sequences);
// True when the project lets the twin's description name structure files outside its folder.
bool TwinAllowsOutsidePaths(const ProjectStore& store, int64_t twin_id);

// A calibration file's camera for a video of width x height: the camera itself, or scaled for a pure resize (with
// a warning); another resolution is refused naming both sizes.
struct VideoCamera {
  CameraModel camera;
  std::vector<std::string> warnings;
};
StatusOr<VideoCamera> LoadCameraForVideo(const std::string& calibration_path, int width, int height);

}  // namespace twinlabel
