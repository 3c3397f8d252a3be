#include <chrono>
#include <memory>

#include "app/command.h"
#include "app/register_io.h"
#include "app/register_snap.h"
#include "labelling/sequence_context.h"
#include "labelling/sequence_stereo.h"
#include "tracking/contour_snap.h"

namespace twinlabel::app {
namespace {

struct SnapArgs {
  std::string project, sequence, init;
  int64_t frame = -1;
  bool stereo = false, write = false, json = false;
};

int RunSnap(const SnapArgs& a) {
  auto store = ProjectStore::Open(a.project, a.write ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  if (a.write && (*store)->read_only())
    return Fail("cannot --write: " + a.project + " is read-only (" + (*store)->read_only_reason() + ")");
  auto sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  if (a.frame < 0 || a.frame >= sequence->frame_count)
    return Fail("--frame " + std::to_string(a.frame) + " is outside sequence '" + sequence->name + "' (" +
                std::to_string(sequence->frame_count) + " frames)");
  auto ctx = LoadSequenceContext(**store, *sequence, true);
  if (!ctx.ok()) return Fail(ctx.status());
  auto start = RegistrationStart(a.init, a.frame, **store, sequence->id);
  if (!start.ok()) return Fail(start.status());
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<ContourSnapResult> r = Status::Error("not run");
  if (a.stereo) {
    auto stereo = LoadSequenceStereo(**store, *sequence);
    if (!stereo.ok()) return Fail(stereo.status());
    if (!stereo->has_value())
      return Fail("sequence '" + sequence->name + "' has no right view (attach one with `twinlabel new --right-video`)");
    auto frames = StereoFrames::Open((*stereo)->left_video, (*stereo)->right_video, StereoFramesOptions());
    if (!frames.ok()) return Fail(frames.status());
    auto pair = (*frames)->Frame(a.frame);
    if (!pair.ok()) return Fail(pair.status());
    r = SnapContourStereo(pair->left, pair->right, (*stereo)->stereo, ctx->twin, start->first);
  } else {
    auto image = ctx->video->Frame(a.frame);
    if (!image.ok()) return Fail(image.status());
    r = SnapContour(*image, ctx->camera, ctx->twin, start->first);
  }
  if (!r.ok()) return Fail(r.status().WithContext("contour snap of frame " + std::to_string(a.frame)));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (a.write) {
    if (Status s = WriteRegisteredKeyframe(**store, sequence->id, a.frame, r->cam_from_twin, "register_snap"); !s.ok())
      return Fail(s);
  }
  nlohmann::json doc = PoseJson(r->cam_from_twin);
  doc["cam_from_twin"] = PoseJson(r->cam_from_twin);
  doc["convention"] = "cam_from_twin; OpenCV camera; X_cam = R * X_twin + t (mm)";
  doc["sequence"] = sequence->name;
  doc["frame"] = a.frame;
  doc["start"] = start->second;
  doc["views"] = a.stereo ? 2 : 1;
  doc["rms_before_px"] = r->rms_before_px;
  doc["rms_px"] = r->rms_px;
  doc["rounds"] = r->rounds;
  doc["matched"] = r->matched;
  doc["sampled"] = r->sampled;
  doc["converged"] = r->converged;
  // What "converged" was judged by (the last rounds at the final search range): net motion of the contour along its
  // normals, pose step and the robust edge cost's relative improvement per round.
  doc["last_step_px"] = r->last_step_px;
  doc["last_step_mm"] = r->last_step_mm;
  doc["last_step_deg"] = r->last_step_deg;
  doc["last_relative_improvement"] = r->last_relative_improvement;
  // How well the edges fix the rotation (the snap's figures in the GUI): the standard deviation about the least
  // constrained axis (camera frame), and the edge misfit the candidate snaps were compared by.
  doc["weakest_rotation_sigma_deg"] = r->weakest_rotation_sigma_deg;
  doc["weakest_rotation_axis"] = {r->weakest_rotation_axis.x(), r->weakest_rotation_axis.y(),
                                  r->weakest_rotation_axis.z()};
  doc["edge_misfit"] = r->edge_misfit;
  doc["moved_mm"] = TranslationDistance(r->cam_from_twin, start->first);
  doc["rotated_deg"] = RotationDistance(r->cam_from_twin, start->first) * 180.0 / M_PI;
  doc["time_ms"] = ms;
  doc["written"] = a.write;
  doc["units"] = "mm";
  return PrintRegistration(doc, a.json);
}

}  // namespace

CLI::App* SetupRegisterSnap(CLI::App& register_command, std::function<int()>* run) {
  auto a = std::make_shared<SnapArgs>();
  CLI::App* sub = register_command.add_subcommand(
      "snap", "contour snap of the twin at one frame of a project (silhouette onto image edges); prints cam_from_twin "
              "with the edge distances before and after");
  sub->add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  sub->add_option("--frame", a->frame, "frame (0-based)")->required();
  sub->add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  sub->add_option("--init", a->init,
                  "start pose {\"R\", \"t\"} or a pose-track JSON (its --frame); default: the frame's keyframe, "
                  "else its stored pose");
  sub->add_flag("--stereo", a->stereo, "use both views of a stereo sequence (its right view in the project)");
  sub->add_flag("--write", a->write,
                "store the result as the frame's keyframe (provenance manual: the snap refines an alignment; audited, "
                "replaces an existing keyframe's pose)");
  sub->add_flag("--json", a->json, "print one JSON document");
  *run = [a] { return RunSnap(*a); };
  return sub;
}

}  // namespace twinlabel::app
