#pragma once
// Hostile conditions for synthetic scenes: interruptions (black, blank), smoke, sliding speculars, blur bursts,
// exposure steps and flicker, a burned-in console overlay, duplicated frames and camera excursions that take the
// organ out of view. Everything is scheduled per frame, deterministically from the seed, before rendering; the
// image-space effects are applied by synth_effects.h, the excursion by the scene's camera motion.
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel {

// One kind of degradation; the values are bits of SynthDegradeOptions::enabled.
enum class SynthDegradation : uint32_t {
  kBlack = 1u << 0,       // scope pulled out: black frames with a little sensor noise
  kBlank = 1u << 1,       // scope wiped on gauze: near-uniform light frames
  kSmoke = 1u << 2,       // smooth, drifting grey-white haze, partial to dense
  kSpeculars = 1u << 3,   // saturated highlights sliding over the organ independently of its texture
  kBlur = 1u << 4,        // bursts of linear camera-shake motion blur
  kExposure = 1u << 5,    // sudden gain steps that persist for a while
  kFlicker = 1u << 6,     // frame-to-frame gain jitter
  kOverlay = 1u << 7,     // burned-in console text, icon and clock at fixed image positions
  kDuplicates = 1u << 8,  // the recorder repeats the previous frame
  kLeaveView = 1u << 9,   // a camera excursion takes the organ fully out of the image and back
};

inline constexpr uint32_t kAllSynthDegradations = (1u << 10) - 1;

// All kinds, in the order of their bits.
std::vector<SynthDegradation> AllSynthDegradations();
// CLI and file name of a kind: black, blank, smoke, speculars, blur, exposure, flicker, overlay, duplicates,
// leave-view.
const char* DegradationName(SynthDegradation kind);
// Parses a comma-separated list of names ("all" = every kind, "none" = nothing) into a bit set.
StatusOr<uint32_t> DegradationsFromNames(const std::string& comma_separated);
// The names of the bits set in `bits`, in bit order.
std::vector<std::string> DegradationNames(uint32_t bits);

// What to degrade and how often. Durations and periods are in seconds of video time; each periodic kind has
// exactly one event per period window (placed at a random point of its middle 70 %).
struct SynthDegradeOptions {
  uint32_t enabled = 0;  // bits of SynthDegradation; 0 = a clean scene
  // Black interruptions: one gap of black_s every black_every_s.
  double black_every_s = 5.0;
  double black_s = 0.2;
  // Blank (washed-out light) interruptions; they never overlap a black gap.
  double blank_every_s = 15.0;
  double blank_s = 0.4;
  // Smoke spans of smoke_min_s .. smoke_max_s (including 0.6 s ramps in and out), one per smoke_every_s;
  // every other span is dense (peak density 0.9-1), the others partial (0.3-0.7).
  double smoke_every_s = 12.0;
  double smoke_min_s = 2.0;
  double smoke_max_s = 5.0;
  // Density (0-1) from which smoke hides the organ (visible = false).
  double dense_smoke = 0.85;
  // Number of specular blobs sliding over the organ.
  int specular_blobs = 3;
  // Blur bursts of blur_min_s .. blur_max_s, kernel blur_min_px .. blur_max_px long at 640 px image width
  // (scaled with the width), one per blur_every_s.
  double blur_every_s = 10.0;
  double blur_min_s = 0.2;
  double blur_max_s = 0.5;
  double blur_min_px = 10.0;
  double blur_max_px = 25.0;
  // Exposure steps of exposure_min_s .. exposure_max_s, gain alternately exposure_low or exposure_high, one per
  // exposure_every_s.
  double exposure_every_s = 8.0;
  double exposure_min_s = 1.0;
  double exposure_max_s = 3.0;
  double exposure_low = 0.6;
  double exposure_high = 1.5;
  // Flicker: relative standard deviation of the per-frame gain.
  double flicker = 0.04;
  // Duplicated frames per second on average (never two in a row, never frame 0).
  double duplicates_per_s = 0.5;
  // Camera excursions: one per leave_every_s; the camera turns by leave_angle_rad about an axis in the image
  // plane over leave_ramp_s, stays away leave_min_s .. leave_max_s, and turns back over leave_ramp_s.
  double leave_every_s = 20.0;
  double leave_ramp_s = 0.35;
  double leave_min_s = 0.3;
  double leave_max_s = 1.0;
  double leave_angle_rad = 1.48;  // about 85 degrees
  // Share of image pixels showing the twin below which the organ counts as out of view (visible = false).
  double min_visible_fraction = 0.01;

  bool Has(SynthDegradation kind) const { return (enabled & static_cast<uint32_t>(kind)) != 0; }
  bool Any() const { return enabled != 0; }
  // Empty when valid, else what is wrong (for a user).
  std::string Problem() const;
  bool Check() const { return Problem().empty(); }
};

// synth.json's record of the options (names of the enabled kinds and every parameter).
nlohmann::json DegradeOptionsToJson(const SynthDegradeOptions& options);

// A scheduled event: frames first .. last (inclusive) of one kind; `peak` is the smoke density, the blur length
// (px), the exposure gain or the excursion angle (rad), 1 for interruptions.
struct SynthDegradeSpan {
  SynthDegradation kind = SynthDegradation::kBlack;
  int first = 0;
  int last = 0;
  double peak = 1.0;
};

// What happens at one frame (before rendering; whether the organ is visible also depends on the render).
struct SynthFrameDegrade {
  bool black = false;
  bool blank = false;
  int blank_event = -1;             // index of the blank span (its colour), -1 when none
  double smoke_density = 0;         // 0 = clear, 1 = opaque
  double blur_px = 0;               // motion-blur kernel length (px), 0 = none
  double blur_angle_rad = 0;        // kernel direction in the image, from +x towards +y
  double gain = 1.0;                // exposure step times flicker
  bool exposure_step = false;       // an exposure step is active
  bool duplicate = false;           // the recorder repeats the previous decoded frame here
  int shown_frame = 0;              // the scene frame whose image this decoded frame shows
  double pan_rad = 0;               // excursion angle (0 = on the normal path)
  Eigen::Vector2d pan_axis = Eigen::Vector2d::UnitY();  // rotation axis in the camera's x-y plane
};

// The per-frame schedule of one scene.
struct SynthConditionSchedule {
  SynthDegradeOptions options;
  uint32_t seed = 0;  // seeds the per-frame image effects (noise, smoke, speculars)
  double fps = 60.0;
  std::vector<SynthFrameDegrade> frames;
  std::vector<SynthDegradeSpan> spans;  // every scheduled event, by kind then time
};

// Schedules the enabled degradations over num_frames at fps, deterministically from seed; blur lengths are
// scaled to image_width (px). Throws std::invalid_argument when !options.Check().
SynthConditionSchedule MakeDegradeSchedule(const SynthDegradeOptions& options, int num_frames, double fps,
                                           uint32_t seed, int image_width = 640);

}  // namespace twinlabel
