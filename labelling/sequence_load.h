#pragma once
// Opening a sequence as every command does (LoadSequenceContext is its strict mode): the stored intrinsics and
// prototype_from_twin, the stored (relinked) paths, the video-size check and the guard against a video path that is
// neither a file nor an image folder. The tolerant mode, for the workstation, collects what could not be loaded
// (a missing video, calibration or twin) as problems the user may relink (labelling/relink.h) and loads the rest.
#include <string>
#include <vector>

#include "labelling/sequence_context.h"

namespace twinlabel {

// Something of a sequence that could not be loaded in tolerant mode.
struct LoadProblem {
  enum class Kind { kVideo, kTwin, kCalibration } kind = Kind::kVideo;
  std::string path;     // the resolved path that failed ("" when none is stored)
  std::string message;  // why, naming the stored path and what to do
};

struct SequenceLoadOptions {
  bool open_video = true;
  // Collect a missing or unusable video, calibration or twin in SequenceLoad::problems and load the rest, instead
  // of failing on the first. Without usable intrinsics the camera comes from the sequence's calibration file,
  // else (with a video) from a 60 degree guess.
  bool tolerant = false;
  VideoOpenOptions video;  // cache and prefetch of the opened video
};

// A sequence as LoadSequence opened it.
struct SequenceLoad {
  SequenceContext context;  // in tolerant mode: camera width 0 with a kCalibration problem, video null with a
                            // kVideo problem, twin empty unless twin_loaded
  bool twin_loaded = false;
  std::string video_path;             // the resolved file the video was opened from
  std::vector<LoadProblem> problems;  // tolerant mode only
};

// Loads the sequence's camera and twin (and video when open_video). Strict: the first missing or unusable file
// fails with a message naming the stored path and where it was looked for. Tolerant: only a store that cannot be
// read fails.
StatusOr<SequenceLoad> LoadSequence(const ProjectStore& store, const SequenceRecord& sequence,
                                    const SequenceLoadOptions& options);

}  // namespace twinlabel
