#include <chrono>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "app/register_io.h"
#include "app/register_learned.h"
#include "labelling/project_store.h"
#include "labelling/sequence_context.h"
#include "tracking/pose_network.h"

namespace twinlabel::app {
namespace {

struct LearnedArgs {
  std::string project, model, card, sequence, frames;
  int64_t stride = 1;
  bool write = false, json = false;
};

StatusOr<std::vector<int64_t>> ParseFrames(const std::string& list, int64_t frame_count, int64_t stride) {
  std::vector<int64_t> frames;
  if (list.empty()) {
    for (int64_t f = 0; f < frame_count; f += stride) frames.push_back(f);
    return frames;
  }
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      size_t used = 0;
      const int64_t f = std::stoll(item, &used);
      if (used != item.size() || f < 0) throw std::invalid_argument(item);
      if (f >= frame_count)
        return Status::Error("frame " + item + " is beyond the sequence (" + std::to_string(frame_count) + " frames)");
      frames.push_back(f);
    } catch (const std::exception&) {
      return Status::Error("--frames must be a comma-separated list of frame numbers, got '" + item + "'");
    }
  }
  return frames;
}

// Mean distance (mm) of the twin's parenchyma vertices (every 8th) under two poses.
double VertexDistanceMm(const PatientTwin& twin, const Rigid3& a, const Rigid3& b) {
  const int idx = twin.FindRole(StructureRole::kParenchyma);
  const TriangleMesh& mesh = twin.structures.at(idx >= 0 ? idx : 0).mesh;
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < mesh.positions.size(); i += 8, ++n) {
    const Eigen::Vector3d p = mesh.positions[i].cast<double>();
    sum += (a * p - b * p).norm();
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

int RunLearned(const LearnedArgs& a) {
  if (a.stride < 1) return Fail("--stride must be >= 1");
  auto network = PoseNetwork::Load(a.model, a.card);
  if (!network.ok()) return Fail(network.status());
  auto store = ProjectStore::Open(a.project, a.write ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  auto sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  auto ctx = LoadSequenceContext(**store, *sequence, true);
  if (!ctx.ok()) return Fail(ctx.status());
  auto frames = ParseFrames(a.frames, sequence->frame_count, a.stride);
  if (!frames.ok()) return Fail(frames.status());
  auto standardiser = network->MakeStandardiser(ctx->camera);
  if (!standardiser.ok()) return Fail(standardiser.status().WithContext("sequence " + sequence->name));

  nlohmann::json out_frames = nlohmann::json::array();
  std::vector<FramePose> poses;
  double ms_sum = 0, err_sum = 0;
  int64_t err_count = 0;
  for (int64_t f : *frames) {
    auto image = ctx->video->Frame(f);
    if (!image.ok()) return Fail(image.status().WithContext(sequence->name + " frame " + std::to_string(f)));
    const auto t0 = std::chrono::steady_clock::now();
    auto p = network->PredictFrame(*standardiser, *image, ctx->twin.prototype_from_twin);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!p.ok()) return Fail(p.status().WithContext(sequence->name + " frame " + std::to_string(f)));
    ms_sum += ms;
    nlohmann::json j = PoseJson(p->cam_from_twin);
    j["index"] = f;
    j["ms"] = ms;
    j["orthonormality"] = p->orthonormality_error;
    // Compare with the label of the frame when there is one (keyframe first, else a computed pose).
    std::optional<Rigid3> label;
    std::string label_source;
    if (auto k = (*store)->GetKeyframe(sequence->id, f); k.ok() && *k) {
      label = (*k)->cam_from_twin;
      label_source = PoseSourceName((*k)->source);
    } else if (auto fp = (*store)->ReadFramePose(sequence->id, f); fp.ok() && *fp &&
                                                                    (*fp)->source != PoseSource::kRegisteredLearned) {
      label = (*fp)->cam_from_twin;
      label_source = PoseSourceName((*fp)->source);
    }
    if (label) {
      const double e = VertexDistanceMm(ctx->twin, p->cam_from_twin, *label);
      j["vertex_error_mm"] = e;
      j["label_source"] = label_source;
      err_sum += e;
      ++err_count;
    }
    out_frames.push_back(j);
    FramePose fp;
    fp.frame = f;
    fp.cam_from_twin = p->cam_from_twin;
    fp.source = PoseSource::kRegisteredLearned;
    poses.push_back(fp);
  }
  if (a.write) {
    if (Status s = (*store)->WriteFramePoses(sequence->id, poses, "register_learned"); !s.ok()) return Fail(s);
  }
  nlohmann::json doc = {{"model", a.model},
                        {"model_version", network->card().version},
                        {"sequence", sequence->name},
                        {"convention", "cam_from_twin; OpenCV camera; X_cam = R * X_model + t (mm)"},
                        {"count", out_frames.size()},
                        {"written", a.write},
                        {"mean_ms", out_frames.empty() ? 0.0 : ms_sum / static_cast<double>(out_frames.size())}};
  if (err_count) doc["mean_vertex_error_mm"] = err_sum / static_cast<double>(err_count);
  doc["frames"] = out_frames;
  if (a.json) {
    PrintJson(doc);
    return kExitOk;
  }
  nlohmann::json summary = doc;
  summary.erase("frames");
  PrintHuman(summary);
  for (const auto& j : out_frames) {
    std::printf("frame %lld: t = [%.2f, %.2f, %.2f] mm", static_cast<long long>(j["index"].get<int64_t>()),
                j["t"][0].get<double>(), j["t"][1].get<double>(), j["t"][2].get<double>());
    if (j.contains("vertex_error_mm"))
      std::printf(", %.2f mm from the %s label", j["vertex_error_mm"].get<double>(),
                  j["label_source"].get<std::string>().c_str());
    std::printf("\n");
  }
  return kExitOk;
}

}  // namespace

CLI::App* SetupRegisterLearned(CLI::App& register_command, std::function<int()>* run) {
  auto a = std::make_shared<LearnedArgs>();
  CLI::App* sub = register_command.add_subcommand(
      "learned", "per-frame cam_from_twin from an image -> pose network (ONNX + model card)");
  sub->add_option("PROJECT", a->project, "project file (.twinlabel)")->required();
  sub->add_option("--model", a->model, "ONNX model; its card is <model>.card.json unless --card")->required();
  sub->add_option("--card", a->card, "model card JSON");
  sub->add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  sub->add_option("--frames", a->frames, "comma-separated frame numbers (default: every --stride-th frame)");
  sub->add_option("--stride", a->stride, "with no --frames: every N-th frame")->capture_default_str();
  sub->add_flag("--write", a->write, "store the poses as registered_learned frame poses");
  sub->add_flag("--json", a->json, "print one JSON document");
  *run = [a] { return RunLearned(*a); };
  return sub;
}

}  // namespace twinlabel::app
