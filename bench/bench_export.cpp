// Regression-format export speed (goal: >= 300 frames/s at 224x224 on 2 cores), with decoding the same frames
// alone as the reference measured in the same run. Usage: bench_export [frames=300] [threads=2]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "assets/synth_writer.h"
#include "assets/video_source.h"
#include "labelling/dataset_export.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"

using namespace twinlabel;
namespace fs = std::filesystem;

static double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_bench_export_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  SynthSceneOptions so;
  so.num_frames = frames;
  std::fprintf(stderr, "making a %d-frame 640x512 synthetic scene...\n", frames);
  const SynthScene scene = MakeSynthScene(so);
  auto written = WriteSynthScene((dir / "scene").string(), scene);
  if (!written.ok()) return std::fprintf(stderr, "%s\n", written.status().message().c_str()), 1;
  auto store = ProjectStore::Create((dir / "p.twinlabel").string());
  AddSequenceOptions add{written->video_path, written->calibration_path, written->twin_path, "", "P1", ""};
  auto seq = AddSequenceFromFiles(**store, add);
  if (!seq.ok()) return std::fprintf(stderr, "%s\n", seq.status().message().c_str()), 1;
  auto imported = ImportKeyframesFromTrack(**store, seq->sequence, scene.GroundTruth(), {}, "gt");
  if (!imported.ok()) return std::fprintf(stderr, "%s\n", imported.status().message().c_str()), 1;

  // Reference: decode every frame once.
  auto t0 = std::chrono::steady_clock::now();
  {
    auto video = VideoSource::Open(written->video_path);
    for (int i = 0; i < frames; ++i) (void)(*video)->Frame(i);
  }
  const double decode_s = Seconds(t0);

  DatasetExportOptions o;
  o.out_dir = (dir / "out").string();
  o.threads = threads;
  Job job;
  t0 = std::chrono::steady_clock::now();
  auto r = ExportDataset(**store, o, job);
  const double export_s = Seconds(t0);
  if (!r.ok()) return std::fprintf(stderr, "%s\n", r.status().message().c_str()), 1;
  std::printf("frames %d, threads %d\n", frames, threads);
  std::printf("decode only:        %7.1f frames/s\n", frames / decode_s);
  std::printf("regression export:  %7.1f frames/s (224x224 JPEG)\n", frames / export_s);
  std::printf("ratio export/decode: %.2f\n", decode_s / export_s);
  std::printf("goal >= 300 frames/s: %s\n", frames / export_s >= 300 ? "met" : "NOT met");
  fs::remove_all(dir);
  return 0;
}
