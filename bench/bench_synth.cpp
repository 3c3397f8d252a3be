// Synthetic scene generation: 300 frames at 640x512 (the `twinlabel synth` defaults), written with 2 render
// threads (goal < 30 s), against references measured in the same run: rendering alone on 1 and 2 threads.
// Usage: bench_synth [frames] [preset] [out_dir]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "assets/synth_writer.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace twinlabel;
  SynthSceneOptions options;
  options.num_frames = argc > 1 ? std::atoi(argv[1]) : 300;
  if (argc > 2) {
    StatusOr<SynthPreset> preset = PresetFromName(argv[2]);
    if (!preset.ok()) {
      std::fprintf(stderr, "%s\n", preset.status().message().c_str());
      return 2;
    }
    options.preset = *preset;
  }
  const std::string out = argc > 3 ? argv[3]
                                   : (std::filesystem::temp_directory_path() / "twinlabel_bench_synth").string();
  auto start = std::chrono::steady_clock::now();
  const SynthScene scene = MakeSynthScene(options);
  const double scene_s = Seconds(start);
  std::printf("scene: %zu twin faces, %zu cavity faces, %d frames %dx%d, preset %s: %.2f s\n",
              scene.kidney.twin.NumFaces(), scene.background.NumFaces(), options.num_frames, options.width,
              options.height, PresetName(options.preset), scene_s);

  auto render_only = [&](int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = RenderSynthSequence(scene, {}, threads, [](int, const SynthFrame&, const SynthFrame*) {
      return Status::Ok();
    });
    if (!s.ok()) std::fprintf(stderr, "render failed: %s\n", s.message().c_str());
    return Seconds(t0);
  };
  const double render1 = render_only(1);
  std::printf("render only, 1 thread : %7.2f s  (%.1f ms/frame)\n", render1, 1000 * render1 / options.num_frames);
  const double render2 = render_only(2);
  std::printf("render only, 2 threads: %7.2f s  (%.1f ms/frame)  speed-up x%.2f\n", render2,
              1000 * render2 / options.num_frames, render1 / render2);

  SynthWriteOptions write;
  write.threads = 2;
  start = std::chrono::steady_clock::now();
  StatusOr<SynthWriteResult> result = WriteSynthScene(out, scene, write);
  const double total = Seconds(start);
  if (!result.ok()) {
    std::fprintf(stderr, "write failed: %s\n", result.status().message().c_str());
    return 1;
  }
  std::printf("write all outputs, 2 threads: %7.2f s  (%.1f ms/frame), %.2fx the 2-thread render alone, "
              "%.2fx the 1-thread render; goal < 30 s for 300 frames: %s\n",
              total, 1000 * total / options.num_frames, total / render2, total / render1,
              total * 300.0 / options.num_frames < 30.0 ? "met" : "MISSED");
  std::printf("twin covers %.1f%% of the image on average (min %.1f%%)\n", 100 * result->mean_twin_fraction,
              100 * result->min_twin_fraction);
  return 0;
}
