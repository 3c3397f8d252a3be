#pragma once
// Adding a recorded video to a project from files on disk (what `twinlabel new` and the GUI's "Add sequence"
// call): reads the video's frame count, fps and size, the calibration's intrinsics and the twin's structures.
#include <cstdint>
#include <string>

#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

struct AddSequenceOptions {
  std::string video_path;        // video file or image folder (required)
  std::string calibration_path;  // OpenCV YAML/XML or another supported calibration (required)
  std::string twin_path;         // *.twin.json, mesh folder or mesh file (required)
  std::string name;              // sequence name; empty: the video's stem
  std::string patient_id;
  std::string side;              // "left", "right" or ""
  bool Check() const { return !video_path.empty() && !calibration_path.empty() && !twin_path.empty(); }
};

struct AddSequenceResult {
  SequenceRecord sequence;
  TwinRecord twin;
  bool twin_reused = false;      // the project already had this twin description
  std::vector<std::string> warnings;  // e.g. the calibration was scaled to the video's size
};

// Reads the three files, then adds the twin (unless the project already has one with the same description path)
// and the sequence. Fails without writing when a file cannot be read, the video is already in the project or the
// calibration is for another resolution (a pure resize of the video is scaled, with a warning).
StatusOr<AddSequenceResult> AddSequenceFromFiles(ProjectStore& store, const AddSequenceOptions& options);

}  // namespace twinlabel
