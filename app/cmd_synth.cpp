#include <algorithm>
#include <chrono>
#include <map>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <regex>
#include <set>
#include <unistd.h>

#include "app/command.h"
#include "assets/synth_degrade.h"
#include "assets/synth_scene.h"
#include "assets/synth_writer.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "labelling/project_store.h"
#include "labelling/sequence_stereo.h"
#include "labelling/synthetic_contours.h"

namespace twinlabel::app {
namespace {

struct SynthArgs {
  std::string out;
  std::string preset = "smooth";
  int frames = 300;
  std::string size = "640x512";
  double fps = 60.0;
  uint32_t seed = 1;
  int keyframe_every = 0;
  int gop = 30;
  int crf = 18;
  int threads = 2;
  double baseline = 4.5;
  bool breathing = false;
  bool distortion = false;
  std::string degrade;
  bool observed_contours = false;
  double contour_noise = 0.0;
  double contour_hidden = 0.0;
  bool json = false;
};

// Progress on stderr: a bar redrawn in place on a terminal, else a line every few seconds.
class Progress {
 public:
  Progress() : tty_(isatty(fileno(stderr)) != 0), last_(std::chrono::steady_clock::now()) {}
  void Update(int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    if (tty_) {
      const int width = 30, filled = total > 0 ? width * done / total : width;
      std::fprintf(stderr, "\rsynth [%s%s] %d/%d", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, total);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (done == total || now - last_ > std::chrono::seconds(3)) {
      std::fprintf(stderr, "synth: %d/%d frames\n", done, total);
      last_ = now;
    }
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point last_;
};

// The frames 0, every, 2 * every, ... each moved to the nearest frame where the organ is visible (the earlier
// one on a tie), without repeats; empty when no frame is visible.
std::vector<int64_t> VisibleKeyframes(const SynthConditions& conditions, int every) {
  const int64_t n = static_cast<int64_t>(conditions.frames.size());
  auto visible = [&](int64_t f) { return f >= 0 && f < n && conditions.frames[f].visible; };
  std::set<int64_t> chosen;
  for (int64_t target = 0; target < n; target += every)
    for (int64_t d = 0; d < n; ++d) {
      if (visible(target - d)) { chosen.insert(target - d); break; }
      if (visible(target + d)) { chosen.insert(target + d); break; }
    }
  return {chosen.begin(), chosen.end()};
}

// project.twinlabel beside the scene: one sequence (video, calibration, twin) and a ground-truth keyframe every
// `every` frames (0, every, 2 * every, ..., each moved to the nearest visible frame). Replaces an earlier
// project of the same name.
// With `contours`, the keyframes also get observed contours of the organ and tumour at their true pose.
StatusOr<std::string> WriteProject(const SynthWriteResult& files, const SynthScene& scene, int every,
                                   const SyntheticContourOptions* contours, int64_t* keyframes,
                                   SyntheticContourResult* contour_result) {
  namespace fs = std::filesystem;
  const fs::path path = fs::path(files.video_path).parent_path() / "project.twinlabel";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  auto store = ProjectStore::Create(path.string());
  if (!store.ok()) return store.status();
  (*store)->set_author("twinlabel synth");
  AddSequenceOptions add;
  add.video_path = files.video_path;
  add.calibration_path = files.calibration_path;
  add.twin_path = files.twin_path;
  add.name = "synth";
  add.patient_id = "synthetic-seed-" + std::to_string(scene.options.seed);
  add.side = "left";
  StatusOr<AddSequenceResult> added = AddSequenceFromFiles(**store, add);
  if (!added.ok()) return added.status();
  if (!files.right_video_path.empty()) {
    // Stereo scenes: the right view and the stereo calib.yaml, so that the workstation can reconstruct the pair.
    AttachStereoOptions stereo;
    stereo.right_video_path = files.right_video_path;
    StatusOr<SequenceStereoRecord> attached = AttachStereoFromFiles(**store, added->sequence.id, stereo);
    if (!attached.ok()) return attached.status();
  }
  KeyframeImportOptions import;
  import.frames = VisibleKeyframes(files.conditions, every);
  *keyframes = 0;
  if (import.frames.empty()) return path.string();  // (an empty list would import every frame)
  StatusOr<KeyframeImportResult> imported =
      ImportKeyframesFromTrack(**store, added->sequence, scene.GroundTruth(), import, "gt.json");
  if (!imported.ok()) return imported.status();
  *keyframes = imported->imported;
  if (contours) {
    std::map<int64_t, Rigid3> truth;
    const PoseTrack gt = scene.GroundTruth();
    for (const PoseTrackFrame& f : gt.frames)
      if (std::binary_search(import.frames.begin(), import.frames.end(), f.index)) truth[f.index] = f.cam_from_twin;
    StatusOr<SyntheticContourResult> stored = StoreSyntheticContours(**store, added->sequence, truth, *contours);
    if (!stored.ok()) return stored.status().WithContext("observed contours");
    *contour_result = *stored;
  }
  return path.string();
}

}  // namespace

void SetupSynth(CLI::App& command, Runner& run) {
  auto args = std::make_shared<SynthArgs>();
  command.add_option("--out", args->out, "output folder")->required();
  command.add_option("--preset", args->preset,
                     "smooth, fast, occlusion, stereo or degraded (smooth motion, every degradation, distortion)")
      ->check(CLI::IsMember({"smooth", "fast", "occlusion", "stereo", "degraded"}));
  command.add_option("--frames", args->frames, "number of frames")->check(CLI::Range(1, 1000000));
  command.add_option("--size", args->size, "frame size WxH (even numbers)");
  command.add_option("--fps", args->fps, "frame rate")->check(CLI::Range(0.1, 1000.0));
  command.add_option("--seed", args->seed, "anatomy, motion and texture seed");
  command.add_option("--keyframe-every", args->keyframe_every, "write project.twinlabel with a GT keyframe every K frames")
      ->check(CLI::Range(1, 1000000));
  command.add_option("--gop", args->gop, "H.264 keyframe interval (frames)")->check(CLI::Range(1, 10000));
  command.add_option("--crf", args->crf, "x264 constant rate factor")->check(CLI::Range(0, 51));
  command.add_option("--threads", args->threads, "render threads")->check(CLI::Range(1, 64));
  command.add_option("--baseline", args->baseline, "stereo baseline (mm)")->check(CLI::Range(0.1, 100.0));
  command.add_flag("--breathing", args->breathing, "add breathing-like rigid organ motion");
  command.add_flag("--distortion", args->distortion, "barrel lens distortion (also in calib.yaml)");
  command.add_option("--degrade", args->degrade,
                     "comma-separated hostile conditions, with any preset: black (0.2 s gap every 5 s), blank (washed-out "
                     "light, 0.4 s every 15 s), smoke (spans, partial and dense), speculars (highlights sliding over the "
                     "organ), blur (motion-blur burst every 10 s), exposure (x0.6 / x1.5 gain steps), flicker, overlay "
                     "(burned-in console text and clock), duplicates (the recorder repeats a frame), leave-view (camera "
                     "turns the organ out of view every 20 s); all; none. Per-frame truth goes to conditions.json");
  command.add_flag("--observed-contours", args->observed_contours,
                   "store observed contours (organ and tumour outlines at the true pose) on the keyframes of "
                   "project.twinlabel (needs --keyframe-every)");
  command.add_option("--contour-noise", args->contour_noise,
                     "Gaussian noise (px, per point) added to the observed contours")
      ->check(CLI::Range(0.0, 100.0));
  command.add_option("--contour-hidden", args->contour_hidden,
                     "share of each observed contour left out: the rest is stored as one open polyline (0-0.9)")
      ->check(CLI::Range(0.0, 0.9));
  command.add_flag("--json", args->json, "print a JSON summary on stdout");
  run = [args]() {
    if (args->observed_contours && args->keyframe_every <= 0) {
      std::cerr << "twinlabel synth: --observed-contours needs --keyframe-every (contours go on the keyframes)\n";
      return kExitUsage;
    }
    std::smatch m;
    const std::regex size_re("^([0-9]+)[xX]([0-9]+)$");
    if (!std::regex_match(args->size, m, size_re)) {
      std::cerr << "twinlabel synth: --size must look like 640x512\n";
      return kExitUsage;
    }
    SynthSceneOptions options;
    options.preset = *PresetFromName(args->preset);
    options.num_frames = args->frames;
    options.width = std::stoi(m[1]);
    options.height = std::stoi(m[2]);
    options.fps = args->fps;
    options.seed = args->seed;
    options.breathing = args->breathing;
    options.distortion = args->distortion;
    options.baseline_mm = args->baseline;
    if (!args->degrade.empty()) {
      StatusOr<uint32_t> bits = DegradationsFromNames(args->degrade);
      if (!bits.ok()) {
        std::cerr << "twinlabel synth: --degrade: " << bits.status().message() << "\n";
        return kExitUsage;
      }
      options.degrade.enabled = *bits;
    }
    if (const std::string why = options.Problem(); !why.empty()) {
      std::cerr << "twinlabel synth: " << why << "\n";
      return kExitUsage;
    }
    const SynthScene scene = MakeSynthScene(options);
    SynthWriteOptions write;
    write.threads = args->threads;
    write.gop = args->gop;
    write.crf = args->crf;
    auto progress = std::make_shared<Progress>();
    write.progress = [progress](int done, int total) { progress->Update(done, total); };
    StatusOr<SynthWriteResult> result = WriteSynthScene(args->out, scene, write);
    if (!result.ok()) return Fail(result.status().WithContext("synth"));
    nlohmann::json doc = {{"out", args->out},
                          {"preset", PresetName(options.preset)},
                          {"frames", result->frames},
                          {"size", {options.width, options.height}},
                          {"fps", options.fps},
                          {"seed", options.seed},
                          {"video", result->video_path},
                          {"calibration", result->calibration_path},
                          {"twin", result->twin_path},
                          {"ground_truth", result->ground_truth_path},
                          {"metadata", result->metadata_path},
                          {"conditions", result->conditions_path},
                          {"degradations", DegradationNames(scene.options.degrade.enabled)},
                          {"twin_faces", scene.kidney.twin.NumFaces()},
                          {"mean_twin_fraction", result->mean_twin_fraction},
                          {"min_twin_fraction", result->min_twin_fraction},
                          {"seconds", result->wall_seconds}};
    if (!result->right_video_path.empty()) doc["right_video"] = result->right_video_path;
    int64_t invisible = 0;
    for (const auto& f : result->conditions.frames) invisible += f.visible ? 0 : 1;
    doc["invisible_frames"] = invisible;
    if (args->keyframe_every > 0) {
      int64_t keyframes = 0;
      SyntheticContourOptions contour_options;
      contour_options.noise_px = args->contour_noise;
      contour_options.hidden_fraction = args->contour_hidden;
      contour_options.seed = args->seed;
      SyntheticContourResult contours;
      StatusOr<std::string> project = WriteProject(*result, scene, args->keyframe_every,
                                                   args->observed_contours ? &contour_options : nullptr, &keyframes,
                                                   &contours);
      if (!project.ok()) return Fail(project.status().WithContext("synth: writing project.twinlabel"));
      doc["project"] = *project;
      doc["keyframes"] = keyframes;
      if (args->observed_contours) {
        doc["observed_contours"] = contours.stored;
        doc["contour_noise_px"] = args->contour_noise;
        doc["contour_hidden_fraction"] = args->contour_hidden;
      }
    }
    if (args->json) PrintJson(doc); else PrintHuman(doc);
    return kExitOk;
  };
}

}  // namespace twinlabel::app
