#pragma once
// Writes a synthetic scene to a folder: video.mp4 (H.264; right.mp4 for stereo), calib.yaml, twin/ (PLY meshes +
// twin.json), gt.json (pose-track JSON of cam_from_twin for every decoded frame), conditions.json (what each
// frame shows: synth_conditions.h) and synth.json (scene parameters). Frames are rendered on several threads;
// degradations are applied and frames encoded in order; the files are identical for identical options.
#include <functional>
#include <optional>
#include <string>

#include "assets/synth_conditions.h"
#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "core/status.h"

namespace twinlabel {

// Called in frame order on the calling thread with the left view and, for stereo scenes, the right view.
// An error stops the sequence.
using SynthFrameConsumer = std::function<Status(int index, const SynthFrame& left, const SynthFrame* right)>;

// Called on a render thread right after frame `index` is rendered, before it waits for its turn: per-frame work
// that depends only on the frame and its index (so the result does not depend on the thread count).
using SynthFramePostProcess = std::function<void(int index, SynthFrame& left, SynthFrame* right)>;

// Renders every frame of the scene with `threads` render threads (one SynthRenderer each), runs `post` (when set)
// on each, and hands the frames to `consume` in order; at most 2 * threads frames wait in memory. Render and
// post-process exceptions become a Status.
Status RenderSynthSequence(const SynthScene& scene, const SynthRenderOptions& render_options, int threads,
                           const SynthFrameConsumer& consume, const SynthFramePostProcess& post = nullptr);

struct SynthWriteOptions {
  int threads = 2;  // render threads (the encoder runs single-threaded on the calling thread: deterministic)
  int gop = 30;     // H.264 keyframe interval (frames)
  int crf = 18;     // x264 constant rate factor
  SynthRenderOptions render;
  // Progress (frames written, total), called on the calling thread after each frame.
  std::function<void(int, int)> progress;
  bool Check() const { return threads >= 1 && threads <= 64 && gop >= 1 && crf >= 0 && crf <= 51 && render.Check(); }
};

struct SynthWriteResult {
  std::string video_path;
  std::string right_video_path;  // empty unless stereo
  std::string calibration_path;
  std::string twin_path;         // twin/twin.json
  std::string ground_truth_path;
  std::string metadata_path;     // synth.json
  std::string conditions_path;   // conditions.json
  int frames = 0;
  double wall_seconds = 0;
  // Fraction of the image showing the twin (left view), mean and minimum over frames.
  double mean_twin_fraction = 0;
  double min_twin_fraction = 0;
  // What every decoded frame shows (the content of conditions.json).
  SynthConditions conditions;
};

// Creates `dir` when needed and writes the scene there (existing files of the same names are replaced).
StatusOr<SynthWriteResult> WriteSynthScene(const std::string& dir, const SynthScene& scene,
                                           const SynthWriteOptions& options = {});

}  // namespace twinlabel
