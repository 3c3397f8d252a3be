#pragma once
// Synthetic laparoscopic scenes with exact ground truth: a procedural kidney twin inside a textured cavity, a
// camera moving by a motion preset, optional breathing, an occluding instrument and a stereo partner camera.
// World frame = the twin frame at rest (mm); camera frames OpenCV.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "assets/calibration_io.h"
#include "assets/pose_track.h"
#include "assets/synth_degrade.h"
#include "assets/synth_kidney.h"
#include "core/camera_model.h"
#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

// smooth: slow orbit, depth 150-250 mm. fast: faster rotation and depth change with hand tremor. occlusion:
// smooth plus an instrument sweeping across the organ and a lighting change. stereo: smooth plus a right camera.
// degraded: smooth motion with every degradation of synth_degrade.h and barrel distortion (for long sequences).
enum class SynthPreset { kSmooth, kFast, kOcclusion, kStereo, kDegraded };

const char* PresetName(SynthPreset preset);
StatusOr<SynthPreset> PresetFromName(const std::string& name);

struct SynthSceneOptions {
  SynthPreset preset = SynthPreset::kSmooth;
  int num_frames = 300;
  int width = 640;   // even (H.264 yuv420p)
  int height = 512;  // even
  double fps = 60.0;
  uint32_t seed = 1;
  // Rigid breathing-like motion of the organ in the world (about 5 mm, 2 degrees, 4 s period).
  bool breathing = false;
  // Barrel lens distortion: frames are rendered pinhole and warped, the calibration carries the coefficients.
  bool distortion = false;
  // Stereo baseline (mm): right_from_left = (I, (-baseline, 0, 0)), so disparity = f * baseline / z.
  double baseline_mm = 4.5;
  // Hostile conditions (none by default); the degraded preset enables all of them on top of these.
  SynthDegradeOptions degrade;
  // Empty when valid, else what is wrong (for a user).
  std::string Problem() const;
  bool Check() const { return Problem().empty(); }
};

// The state of the scene at one frame.
struct SynthFrameState {
  double time_s = 0;
  Rigid3 cam_from_world;    // left camera
  Rigid3 world_from_twin;   // identity without breathing
  Rigid3 cam_from_twin;     // the ground truth: cam_from_world * world_from_twin
  bool instrument_visible = false;
  Rigid3 cam_from_instrument;                                 // left camera frame; shaft along instrument +x
  float light_gain = 1.f;                                     // multiplies the light at the camera
  Eigen::Vector3f light_rgb = Eigen::Vector3f::Ones();        // light colour
};

struct SynthScene {
  SynthSceneOptions options;
  SynthKidney kidney;        // the twin (and its drawn anatomy)
  TriangleMesh background;   // closed, textured cavity around organ and camera, world frame; not part of the twin
  TriangleMesh instrument;   // capped shaft, instrument frame: tip at the origin, axis +x
  CameraModel camera;        // left camera, with distortion when enabled
  std::optional<CameraModel> right_camera;
  std::optional<Rigid3> right_from_left;
  uint32_t texture_seed = 0;
  std::vector<SynthFrameState> frames;
  // Per-frame degradations (all frames clean without options.degrade); the camera excursions of leave-view
  // are already in `frames`.
  SynthConditionSchedule schedule;

  bool IsStereo() const { return right_camera.has_value(); }
  // calib.yaml content: left (and right + right_from_left + Q for stereo).
  Calibration MakeCalibration() const;
  // gt.json content: cam_from_twin of every decoded frame, camera K and distortion, fps. A duplicated frame
  // shows the image of the frame before it, so its pose is that frame's (and it carries "duplicate_of").
  PoseTrack GroundTruth() const;
};

// Builds the scene for the options (throws std::invalid_argument when !options.Check()). For the degraded
// preset, scene.options holds what it implies (every degradation, distortion).
SynthScene MakeSynthScene(const SynthSceneOptions& options);

}  // namespace twinlabel
