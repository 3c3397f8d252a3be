#pragma once
// Stereo sequences: attaching a right video and a stereo calibration to a project's sequence (what `twinlabel new
// --right-video` and `twinlabel synth --preset stereo` call), and opening the pair of a stereo sequence.
#include <cstdint>
#include <memory>
#include <string>

#include "assets/calibration_io.h"
#include "assets/stereo_frames.h"
#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

struct AttachStereoOptions {
  std::string right_video_path;        // required: the right view, same frame count and size as the left video
  std::string calibration_path;        // stereo calibration; empty = the sequence's calibration (must be stereo)
  std::string layout = "two-files";    // only two-files for now (packed layouts: `twinlabel register stereo`)
};

// Checks the files (right video readable, same size and frame count as the sequence; calibration stereo, its left
// camera the sequence's size) and stores the record (ProjectStore::SetSequenceStereo, audited). Nothing is
// written on failure.
StatusOr<SequenceStereoRecord> AttachStereoFromFiles(ProjectStore& store, int64_t sequence_id,
                                                     const AttachStereoOptions& options);

// What a stereo sequence needs to reconstruct: absolute paths and the loaded stereo calibration.
struct SequenceStereo {
  SequenceStereoRecord record;
  std::string left_video;   // absolute
  std::string right_video;  // absolute
  std::string calibration;  // absolute path of the stereo calibration used
  Calibration stereo;       // IsStereo()
};

// The stereo view of a sequence: nullopt for a mono sequence, an error when the stored files are unusable.
StatusOr<std::optional<SequenceStereo>> LoadSequenceStereo(const ProjectStore& store, const SequenceRecord& sequence);

}  // namespace twinlabel
