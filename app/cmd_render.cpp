#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "app/progress.h"
#include "labelling/review_render.h"
#include "labelling/see_through_overlay.h"

namespace twinlabel::app {
namespace {

struct RenderArgs {
  std::string project, out, sequence, structures, mode = "both";
  int64_t first = 0, last = -1;
  std::string opacity = "1";
  bool depth_only = false;
  bool no_legend = false;
  bool json = false;
};

int RunRender(const RenderArgs& a) {
  ReviewRenderOptions o;
  o.out_path = a.out;
  o.first = a.first;
  o.last = a.last;
  // --opacity: a multiplier of every opacity (as before), or STRUCTURE=A,... per structure.
  if (a.opacity.find('=') == std::string::npos) {
    char* end = nullptr;
    const double scale = std::strtod(a.opacity.c_str(), &end);
    if (a.opacity.empty() || end != a.opacity.c_str() + a.opacity.size() || !(scale >= 0 && scale <= 1)) {
      std::cerr << "twinlabel render: --opacity must be a multiplier from 0 to 1 or STRUCTURE=A,...\n";
      return kExitUsage;
    }
    o.style.opacity_scale = static_cast<float>(scale);
  } else {
    StatusOr<std::map<std::string, float>> overrides = ParseOpacityOverrides(a.opacity);
    if (!overrides.ok()) {
      std::cerr << "twinlabel render: --opacity: " << overrides.status().message() << "\n";
      return kExitUsage;
    }
    o.opacity = *overrides;
  }
  o.see_through = !a.depth_only;
  o.legend = !a.no_legend;
  if (a.mode == "fill") o.style.contour = false;
  else if (a.mode == "contour") o.style.fill = false;
  else if (a.mode != "both") return Fail("--mode must be fill, contour or both");
  std::stringstream ss(a.structures);
  for (std::string s; std::getline(ss, s, ',');)
    if (!s.empty()) o.structures.push_back(s);
  auto store = ProjectStore::Open(a.project, OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  auto seq = (*store)->FindSequence(a.sequence);
  if (!seq.ok()) return Fail(seq.status());
  Job job("render");
  StatusOr<ReviewRenderResult> r = Status::Error("render did not run");
  {
    ProgressPrinter progress(job, "render");
    r = RenderReviewVideo(**store, *seq, o, job);
  }
  if (!r.ok()) return Fail(r.status());
  const nlohmann::json doc = {{"out", a.out}, {"frames", r->frames}, {"frames_with_pose", r->frames_with_pose},
                              {"frames_flagged", r->frames_flagged}};
  if (a.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupRender(CLI::App& command, Runner& run) {
  auto a = std::make_shared<RenderArgs>();
  command.add_option("PROJECT", a->project, "project file (.twinlabel)")->required();
  command.add_option("--out", a->out, "output video (.mp4, H.264)")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  command.add_option("--from", a->first, "first frame");
  command.add_option("--to", a->last, "last frame (inclusive)");
  command.add_option("--structures", a->structures, "comma-separated structure names (default: visible ones)");
  command.add_option("--mode", a->mode, "fill | contour | both")->capture_default_str();
  command.add_option("--opacity", a->opacity,
                     "opacity multiplier 0-1, or per structure: STRUCTURE=A,... (A 0-1, replacing the twin's)")
      ->capture_default_str();
  command.add_flag("--depth-only", a->depth_only,
                   "draw only what the depth test leaves (internal structures hidden by the parenchyma)");
  command.add_flag("--no-legend", a->no_legend, "leave out the legend of structure colours and opacities");
  command.add_flag("--json", a->json, "print the summary as JSON");
  run = [a] { return RunRender(*a); };
}

}  // namespace twinlabel::app
