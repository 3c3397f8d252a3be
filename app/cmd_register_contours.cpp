#include <chrono>
#include <memory>
#include <set>
#include <sstream>

#include "app/command.h"
#include "app/register_contours.h"
#include "app/register_io.h"
#include "labelling/sequence_context.h"
#include "tracking/contour_registration.h"

namespace twinlabel::app {
namespace {

struct ContoursArgs {
  std::string project, sequence, init, structures;
  int64_t frame = -1;
  double edge_weight = 0.0;
  bool write = false, json = false;
};

int RunContours(const ContoursArgs& a) {
  auto store = ProjectStore::Open(a.project, a.write ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  if (a.write && (*store)->read_only())
    return Fail("cannot --write: " + a.project + " is read-only (" + (*store)->read_only_reason() + ")");
  auto sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  if (a.frame < 0 || a.frame >= sequence->frame_count)
    return Fail("--frame " + std::to_string(a.frame) + " is outside sequence '" + sequence->name + "' (" +
                std::to_string(sequence->frame_count) + " frames)");
  const bool use_edges = a.edge_weight > 0;
  auto ctx = LoadSequenceContext(**store, *sequence, /*open_video=*/use_edges);
  if (!ctx.ok()) return Fail(ctx.status());
  std::set<std::string> only;
  std::stringstream ss(a.structures);
  for (std::string s; std::getline(ss, s, ',');)
    if (!s.empty()) only.insert(s);
  auto stored = (*store)->ListObservedContours(sequence->id, a.frame, a.frame);
  if (!stored.ok()) return Fail(stored.status());
  std::vector<StructureContour> contours;
  for (const ObservedContour& c : *stored)
    if (only.empty() || only.count(c.structure)) contours.push_back({c.structure, c.points_px, c.closed});
  if (contours.empty())
    return Fail("frame " + std::to_string(a.frame) + " has no observed contour" +
                (only.empty() ? std::string() : " of " + a.structures) + " (add one with `twinlabel contours add`)");
  auto start = RegistrationStart(a.init, a.frame, **store, sequence->id);
  if (!start.ok()) return Fail(start.status());
  cv::Mat image;
  if (use_edges) {
    auto frame = ctx->video->Frame(a.frame);
    if (!frame.ok()) return Fail(frame.status());
    image = *frame;
  }
  ContourRegistrationOptions options;
  options.edge_weight = a.edge_weight;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = RegisterToContours(ctx->camera, ctx->twin, start->first, contours, options, image);
  if (!r.ok()) return Fail(r.status().WithContext("contour alignment of frame " + std::to_string(a.frame)));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (a.write) {
    if (Status s = WriteRegisteredKeyframe(**store, sequence->id, a.frame, r->cam_from_twin, "register_contours");
        !s.ok())
      return Fail(s);
  }
  nlohmann::json doc = PoseJson(r->cam_from_twin);
  doc["cam_from_twin"] = PoseJson(r->cam_from_twin);
  doc["convention"] = "cam_from_twin; OpenCV camera; X_cam = R * X_twin + t (mm)";
  doc["sequence"] = sequence->name;
  doc["frame"] = a.frame;
  doc["start"] = start->second;
  doc["contours"] = contours.size();
  doc["contour_mean_px_before"] = r->mean_px_before;
  doc["contour_mean_px"] = r->mean_px;
  doc["rounds"] = r->rounds;
  doc["points"] = r->points;
  doc["converged"] = r->converged;
  doc["edge_weight"] = a.edge_weight;
  if (use_edges) {  // the silhouette-to-edge term's last round
    doc["edge_sampled"] = r->edge_sampled;
    doc["edge_matched"] = r->edge_matched;
    doc["edge_rms_px"] = r->edge_rms_px;
  }
  doc["moved_mm"] = TranslationDistance(r->cam_from_twin, start->first);
  doc["rotated_deg"] = RotationDistance(r->cam_from_twin, start->first) * 180.0 / M_PI;
  doc["time_ms"] = ms;
  doc["written"] = a.write;
  doc["units"] = "mm";
  return PrintRegistration(doc, a.json);
}

}  // namespace

CLI::App* SetupRegisterContours(CLI::App& register_command, std::function<int()>* run) {
  auto a = std::make_shared<ContoursArgs>();
  CLI::App* sub = register_command.add_subcommand(
      "contours", "contour-guided alignment of the twin at one frame to its observed contours; prints cam_from_twin "
                  "with the contour error before and after");
  sub->add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  sub->add_option("--frame", a->frame, "frame (0-based)")->required();
  sub->add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  sub->add_option("--structures", a->structures, "comma-separated structures whose contours are used (default: all)");
  sub->add_option("--init", a->init,
                  "start pose {\"R\", \"t\"} or a pose-track JSON (its --frame); default: the frame's keyframe, "
                  "else its stored pose");
  sub->add_option("--edge-weight", a->edge_weight,
                  "weight of the silhouette-to-edge term (the twin's silhouette pulled onto the frame's image edges, "
                  "as `register snap`), per edge match relative to one contour point; 0 = off (default)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--write", a->write, "store the result as the frame's keyframe (provenance manual; audited)");
  sub->add_flag("--json", a->json, "print one JSON document");
  *run = [a] { return RunContours(*a); };
  return sub;
}

}  // namespace twinlabel::app
