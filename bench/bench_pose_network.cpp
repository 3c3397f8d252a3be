// Learned registration per frame on the CPU (goal: <= 10 ms for pre-processing + inference + post-processing)
// with the shipped model of tools/train/model/, on in-memory synthetic frames of the demo's 640x512 camera.
// Reference measured in the same run: the standardising remap alone. Usage: bench_pose_network [frames=200]
// [model=tools/train/model/pose_net.onnx], run from the repository root.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"
#include "tracking/pose_network.h"

using namespace twinlabel;

static double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

static double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 200;
  const std::string model = argc > 2 ? argv[2] : "tools/train/model/pose_net.onnx";  // run from the repository root
  cv::setNumThreads(1);
  auto net = PoseNetwork::Load(model);
  if (!net.ok()) return std::fprintf(stderr, "%s\n", net.status().message().c_str()), 1;
  SynthSceneOptions so;
  so.num_frames = std::min(frames, 60);
  const SynthScene scene = MakeSynthScene(so);
  SynthRenderer renderer(scene);
  std::vector<cv::Mat> images;
  for (int i = 0; i < so.num_frames; ++i) images.push_back(renderer.Render(i).bgr);
  auto st = net->MakeStandardiser(scene.camera);
  if (!st.ok()) return std::fprintf(stderr, "%s\n", st.status().message().c_str()), 1;

  std::vector<double> remap_ms, total_ms, infer_ms;
  for (int i = 0; i < frames; ++i) {
    const cv::Mat& frame = images[static_cast<size_t>(i) % images.size()];
    auto t0 = std::chrono::steady_clock::now();
    auto standard = st->Apply(frame);
    remap_ms.push_back(Ms(t0));
    auto t1 = std::chrono::steady_clock::now();
    auto blob = net->MakeInput(*standard);
    auto out = net->Run(*blob);
    infer_ms.push_back(Ms(t1));
    auto t2 = std::chrono::steady_clock::now();
    auto p = net->PredictFrame(*st, frame, scene.kidney.twin.prototype_from_twin);
    total_ms.push_back(Ms(t2));
    if (!p.ok() || !out.ok()) return std::fprintf(stderr, "prediction failed\n"), 1;
  }
  double sum = 0;
  for (double t : total_ms) sum += t;
  const int s = net->card().input_size;
  std::printf("pose network %dx%d on 640x512 frames, %d frames, 1 thread\n", s, s, frames);
  std::printf("  standardising remap (reference): median %.3f ms\n", Median(remap_ms));
  std::printf("  normalise + inference:           median %.3f ms\n", Median(infer_ms));
  std::printf("  whole PredictFrame:              median %.3f ms (%.1fx the remap), mean %.3f ms, %.0f frames/s\n",
              Median(total_ms), Median(total_ms) / std::max(1e-9, Median(remap_ms)), sum / frames,
              1000.0 * frames / sum);
  std::printf("  goal 10 ms per frame: %s\n", Median(total_ms) <= 10.0 ? "met" : "NOT met");
  return 0;
}
