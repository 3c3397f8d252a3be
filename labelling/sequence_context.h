#pragma once
// Everything needed to work on one sequence: its record, camera, twin (meshes loaded, display state from the
// store) and, optionally, its opened video. Shared by export, rendering, checks and the GUI.
#include <memory>

#include "assets/video_source.h"
#include "core/camera_model.h"
#include "core/twin.h"
#include "labelling/project_store.h"

namespace twinlabel {

// The camera stored with a sequence (intrinsics copied from its calibration at import).
CameraModel SequenceCamera(const SequenceRecord& sequence);

struct SequenceContext {
  SequenceRecord sequence;
  TwinRecord twin_record;
  PatientTwin twin;  // structure colours/opacity/visibility from the store, prototype_from_twin from the record
  CameraModel camera;
  std::unique_ptr<VideoSource> video;  // null unless requested
};

// Loads the sequence's twin (and video when open_video). Missing files give a message naming the stored path
// and where it was looked for, so the user can relink; a video whose size is not the sequence's camera size is
// refused.
StatusOr<SequenceContext> LoadSequenceContext(const ProjectStore& store, const SequenceRecord& sequence,
                                              bool open_video = true);

// Ok when the sequence's twin is registered to the shape prototype (has prototype_from_twin); else an error that
// says why it is needed (`why`, e.g. "the model predicts poses in the prototype's frame") and names the command
// that registers it: `twinlabel register canonical TWIN --project PROJECT`.
Status RequirePrototypeRegistration(const ProjectStore& store, const SequenceContext& ctx,
                                    const std::string& project_path, const std::string& why);

}  // namespace twinlabel
