// UI frame time of the workstation at 1280x1024 with a 500k-triangle twin: overlay cached (idle), re-rendered every
// frame with the full meshes (what dragging cost before the level of detail), and re-rendered every frame with the
// coarse level of detail (what dragging draws now), against an empty-frame reference (same window, no project)
// measured in the same run. The runs are interleaved `rounds` times and the medians of the rounds reported.
// Needs a display: xvfb-run -a -s "-screen 0 1280x1024x24" bench_ui [triangles] [frames]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <vector>

#include "assets/twin_io.h"
#include "core/mesh_primitives.h"
#include "labelling/project_store.h"
#include "ui/workstation.h"

namespace fs = std::filesystem;
using namespace twinlabel;

namespace {

std::vector<double> ReadTimes(const std::string& path) {
  std::vector<double> t;
  std::ifstream in(path);
  for (double v; in >> v;) t.push_back(v);
  return t;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string MakeProject(const fs::path& dir, int triangles) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int frequency = std::max(1, static_cast<int>(std::sqrt(triangles / 20.0) + 0.5));
  PatientTwin twin;
  twin.name = "bench";
  TwinStructure s;
  s.name = "parenchyma";
  s.role = StructureRole::kParenchyma;
  s.mesh = MakeEllipsoid(Eigen::Vector3d(35, 55, 28), frequency);
  twin.structures.push_back(s);
  auto json = SaveTwin((dir / "twin").string(), twin);
  if (!json.ok()) { std::fprintf(stderr, "%s\n", json.status().message().c_str()); std::exit(1); }
  const std::string project = (dir / "bench.twinlabel").string();
  auto store = ProjectStore::Create(project);
  if (!store.ok()) { std::fprintf(stderr, "%s\n", store.status().message().c_str()); std::exit(1); }
  TwinRecord tr;
  tr.name = "bench";
  tr.description_path = *json;
  tr.structures.push_back({"parenchyma", StructureRole::kParenchyma, "parenchyma.ply", {0.9f, 0.4f, 0.3f}, 0.6f, true});
  auto twin_id = (*store)->AddTwin(tr);
  SequenceRecord seq;
  seq.name = "bench";
  seq.video_path = (dir / "none.mp4").string();
  seq.twin_id = *twin_id;
  seq.fps = 30;
  seq.frame_count = 300;
  seq.width = 1280;
  seq.height = 1024;
  seq.fx = seq.fy = 1100;
  seq.cx = 639.5;
  seq.cy = 511.5;
  if (auto added = (*store)->AddSequence(seq); !added.ok()) {
    std::fprintf(stderr, "%s\n", added.status().message().c_str());
    std::exit(1);
  }
  std::printf("twin: %zu triangles\n", twin.NumFaces());
  return project;
}

double Run(const std::string& project, int frames, bool force, bool coarse, const std::string& times_path) {
  ui::WorkstationOptions o;
  o.project = project;
  o.width = 1280;
  o.height = 1024;
  o.max_frames = frames;
  o.vsync = false;
  o.force_overlay_render = force;
  o.force_coarse_overlay = coarse;
  o.frame_times_path = times_path;
  if (ui::RunWorkstation(o) != 0) std::exit(1);
  std::vector<double> t = ReadTimes(times_path);
  if (t.size() > 5) t.erase(t.begin(), t.begin() + 5);  // warm-up
  return Median(t);
}

}  // namespace

int main(int argc, char** argv) {
  const int triangles = argc > 1 ? std::atoi(argv[1]) : 500000;
  const int frames = argc > 2 ? std::atoi(argv[2]) : 60;
  const int rounds = argc > 3 ? std::max(1, std::atoi(argv[3])) : 3;
  const fs::path dir = fs::temp_directory_path() / "twinlabel_bench_ui";
  const std::string project = MakeProject(dir, triangles);
  const std::string times = (dir / "times.txt").string();
  std::vector<double> empty, cached, full, coarse;
  for (int r = 0; r < rounds; ++r) {
    empty.push_back(Run("", frames, false, false, times));
    cached.push_back(Run(project, frames, false, false, times));
    full.push_back(Run(project, frames, true, false, times));
    coarse.push_back(Run(project, frames, true, true, times));
  }
  const double empty_ms = Median(empty), cached_ms = Median(cached), full_ms = Median(full), coarse_ms = Median(coarse);
  std::printf("%d rounds of %d frames each, medians\n", rounds, frames);
  std::printf("empty UI frame                   %8.2f ms (%6.1f fps)  ratio 1.00\n", empty_ms, 1000.0 / empty_ms);
  std::printf("twin, overlay cached (idle)      %8.2f ms (%6.1f fps)  ratio %.2f\n", cached_ms, 1000.0 / cached_ms,
              cached_ms / empty_ms);
  std::printf("twin, full mesh every frame      %8.2f ms (%6.1f fps)  ratio %.2f\n", full_ms, 1000.0 / full_ms,
              full_ms / empty_ms);
  std::printf("twin, coarse LOD every frame     %8.2f ms (%6.1f fps)  ratio %.2f (drag: coarse/full %.2f)\n",
              coarse_ms, 1000.0 / coarse_ms, coarse_ms / empty_ms, coarse_ms / full_ms);
  return 0;
}
