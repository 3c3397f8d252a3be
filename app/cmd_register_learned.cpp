#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "app/command.h"
#include "app/learned_model_identity.h"
#include "app/register_io.h"
#include "app/register_learned.h"
#include "assets/bop_format.h"
#include "labelling/learned_shard.h"
#include "labelling/project_store.h"
#include "labelling/sequence_context.h"
#include "tracking/contour_metrics.h"
#include "tracking/pose_network_batch.h"
#include "tracking/track_plan.h"

namespace twinlabel::app {
namespace {

struct LearnedArgs {
  std::string project, model, card, sequence, frames, bop_csv, shard, out_poses;
  int64_t stride = 1;
  bool write = false, json = false, assume_prototype_frame = false;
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

// The labels to compare with: a frame's keyframe, else its computed pose unless that is itself registered_learned.
StatusOr<std::map<int64_t, PoseLabel>> ReadLabels(ProjectStore& store, int64_t sequence_id) {
  std::map<int64_t, PoseLabel> labels;
  auto poses = store.ReadFramePoses(sequence_id);
  if (!poses.ok()) return poses.status();
  for (const FramePose& p : *poses)
    if (p.source != PoseSource::kRegisteredLearned) labels[p.frame] = {p.cam_from_twin, PoseSourceName(p.source)};
  auto keyframes = store.ListKeyframes(sequence_id);
  if (!keyframes.ok()) return keyframes.status();
  for (const KeyframeRecord& k : *keyframes) labels[k.frame] = {k.cam_from_twin, PoseSourceName(k.source)};
  return labels;
}

// The pose a prediction is stored as, by --write and in a shard file alike (so a merge stores the same row).
FramePose StoredPose(const LearnedFrameResult& r) {
  FramePose fp;
  fp.frame = r.frame;
  fp.cam_from_twin = r.cam_from_twin;
  fp.source = PoseSource::kRegisteredLearned;
  return fp;
}

// Writes this run's predictions as a shard file (labelling/learned_shard.h) for `poses merge`.
Status WriteShardFile(const ProjectStore& store, const SequenceRecord& sequence, const LearnedModelIdentity& model,
                      int shard_index, int shard_count, int64_t run_frames, const LearnedBatchResult& batch,
                      const std::string& path) {
  StatusOr<TrackShardIdentity> identity = ShardIdentityOf(store, sequence);
  if (!identity.ok()) return identity.status();
  StatusOr<std::string> inputs = LearnedInputsDigest(store, sequence);
  if (!inputs.ok()) return inputs.status();
  LearnedShard shard;
  shard.identity = *identity;
  shard.project_path = store.path();
  shard.camera = SequenceCamera(sequence);
  shard.fps = sequence.fps;
  shard.frame_count = sequence.frame_count;
  shard.model = model;
  shard.inputs_digest = *inputs;
  shard.shard_index = shard_index;
  shard.shard_count = shard_count;
  shard.run_frames = run_frames;
  for (const LearnedFrameResult& r : batch.frames)
    shard.poses.push_back({StoredPose(r), r.orthonormality_error, r.range.outside ? r.range.reasons
                                                                                  : std::vector<std::string>()});
  return WriteLearnedShard(path, shard);
}

int RunLearned(const LearnedArgs& a) {
  if (a.stride < 1) return Fail("--stride must be >= 1");
  int shard_index = 0, shard_count = 1;
  if (!a.shard.empty()) {
    StatusOr<std::pair<int, int>> shard = ParseShard(a.shard);
    if (!shard.ok()) {
      std::cerr << "twinlabel: " << shard.status().message() << std::endl;
      return kExitUsage;
    }
    shard_index = shard->first;
    shard_count = shard->second;
  }
  const bool to_file = !a.out_poses.empty();
  if (to_file && a.write) {
    std::cerr << "twinlabel: --out-poses writes the predictions to its own file (merge it with `twinlabel poses "
                 "merge`); it does not take --write"
              << std::endl;
    return kExitUsage;
  }
  std::optional<LearnedModelIdentity> model_identity;
  if (to_file) {
    StatusOr<LearnedModelIdentity> id = IdentifyLearnedModel(a.model, a.card);
    if (!id.ok()) return Fail(id.status());
    model_identity = *id;
  }
  auto network = PoseNetwork::Load(a.model, a.card);
  if (!network.ok()) return Fail(network.status());
  auto store = ProjectStore::Open(a.project, a.write ? OpenMode::kReadWrite : OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  auto sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  auto ctx = LoadSequenceContext(**store, *sequence, true);
  if (!ctx.ok()) return Fail(ctx.status());
  auto run_frames = ParseFrames(a.frames, sequence->frame_count, a.stride);
  if (!run_frames.ok()) return Fail(run_frames.status());
  // A shard predicts its contiguous part of the run's frames; the parts in order are the whole run.
  const std::vector<int64_t> frames = LearnedShardFrames(*run_frames, shard_index, shard_count);
  auto labels = ReadLabels(**store, sequence->id);
  if (!labels.ok()) return Fail(labels.status());
  // A prototype-frame network gives cam_from_prototype; without the twin's prototype_from_twin the poses would be
  // off by that whole transform (hundreds of mm on a real twin), so refuse rather than print them.
  if (network->card().frame == PoseNetworkFrame::kPrototype && !a.assume_prototype_frame) {
    const Status registered = RequirePrototypeRegistration(
        **store, *ctx, a.project,
        "the model predicts poses in the shape prototype's frame (its poses would be off by the whole twin-to-"
        "prototype transform without one)");
    if (!registered.ok())
      return Fail(registered.message() +
                  "; or pass --assume-prototype-frame if the twin's meshes already are in the prototype's frame");
  }
  auto batch = RunPoseNetworkBatch(*network, *ctx->video, ctx->camera, ctx->twin, frames, *labels);
  if (!batch.ok()) return Fail(batch.status().WithContext("sequence " + sequence->name));

  // The contour alignment error of each predicted pose against the frame's observed contours.
  auto observed = (*store)->ListObservedContours(sequence->id);
  if (!observed.ok()) return Fail(observed.status());
  std::map<int64_t, std::vector<ObservedContour>> contours_by_frame;
  for (ObservedContour& c : *observed) contours_by_frame[c.frame].push_back(std::move(c));
  double contour_px_sum = 0, contour_mm_sum = 0;
  int64_t contours_measured = 0;

  nlohmann::json out_frames = nlohmann::json::array();
  std::vector<FramePose> poses;
  std::vector<Bop19Result> bop_rows;
  for (const LearnedFrameResult& r : batch->frames) {
    nlohmann::json j = PoseJson(r.cam_from_twin);
    j["index"] = r.frame;
    j["ms"] = r.ms;
    j["orthonormality"] = r.orthonormality_error;
    if (r.range.outside) j["outside_training_range"] = r.range.reasons;
    if (r.error) {
      j["vertex_error_mm"] = r.error->vertex_mm;
      j["translation_error_mm"] = r.error->translation_mm;
      j["translation_error_at_file_origin_mm"] = r.error->origin_translation_mm;
      j["rotation_error_deg"] = r.error->rotation_deg;
      j["label_source"] = r.label_source;
    }
    if (auto it = contours_by_frame.find(r.frame); it != contours_by_frame.end()) {
      nlohmann::json list = nlohmann::json::array();
      for (const ObservedContour& c : it->second) {
        auto e = ContourAlignmentError(ctx->camera, ctx->twin, c.structure, r.cam_from_twin, c.points_px, c.closed);
        if (!e.ok()) {
          list.push_back({{"id", c.id}, {"structure", c.structure}, {"problem", e.status().message()}});
          continue;
        }
        list.push_back({{"id", c.id}, {"structure", c.structure}, {"mean_px", e->mean_px},
                        {"hausdorff_px", e->hausdorff_px}, {"mean_mm", e->mean_mm}});
        contour_px_sum += e->mean_px;
        contour_mm_sum += e->mean_mm;
        ++contours_measured;
      }
      j["contour_error"] = list;
    }
    out_frames.push_back(j);
    poses.push_back(StoredPose(r));
    // As `twinlabel export --format bop` names them: scene = sequence id, image = frame, object 1 = the twin.
    Bop19Result row;
    row.scene_id = static_cast<int>(sequence->id);
    row.im_id = static_cast<int>(r.frame);
    row.obj_id = 1;
    row.score = 1.0;
    row.cam_from_model = r.cam_from_twin;
    row.time_s = r.ms / 1000.0;
    bop_rows.push_back(row);
  }
  if (!a.bop_csv.empty()) {
    if (Status s = WriteBop19Csv(a.bop_csv, bop_rows); !s.ok()) return Fail(s);
  }
  if (a.write && !poses.empty()) {
    if (Status s = (*store)->WriteFramePoses(sequence->id, poses, "register_learned"); !s.ok()) return Fail(s);
  }
  if (to_file) {
    if (Status s = WriteShardFile(**store, *sequence, *model_identity, shard_index, shard_count,
                                  static_cast<int64_t>(run_frames->size()), *batch, a.out_poses);
        !s.ok())
      return Fail(s);
  }
  int64_t labelled = 0;
  const PoseError mean_error = batch->MeanError(&labelled);
  nlohmann::json doc = {{"model", a.model},
                        {"model_version", network->card().version},
                        {"sequence", sequence->name},
                        {"convention", "cam_from_twin; OpenCV camera; X_cam = R * X_model + t (mm)"},
                        {"count", out_frames.size()},
                        {"written", a.write},
                        {"mean_ms", batch->MeanMs()},
                        {"fps", batch->FramesPerSecond()}};
  if (!a.bop_csv.empty()) doc["bop_csv"] = a.bop_csv;
  if (shard_count > 1 || !a.shard.empty())
    doc["shard"] = std::to_string(shard_index + 1) + "/" + std::to_string(shard_count);
  if (to_file) {
    doc["out_poses"] = a.out_poses;
    doc["model_digest"] = model_identity->digest;
  }
  // Predictions beyond what the model was trained on: said on stderr too, so a wrong model is not trusted silently.
  const int64_t outside = batch->FramesOutsideTrainingRange();
  doc["training_range_known"] = network->card().distribution.has_value();
  doc["frames_outside_training_range"] = outside;
  if (outside > 0) {
    const LearnedFrameResult* first = nullptr;
    for (const LearnedFrameResult& r : batch->frames)
      if (r.range.outside && first == nullptr) first = &r;
    std::fprintf(stderr,
                 "twinlabel: warning: %lld of %zu predictions lie outside the model's training data (frame %lld: %s); "
                 "the model may be used on another anatomy or camera than it was trained on\n",
                 static_cast<long long>(outside), batch->frames.size(), static_cast<long long>(first->frame),
                 first->range.reasons.front().c_str());
  }
  if (labelled) {
    doc["labelled"] = labelled;
    doc["mean_vertex_error_mm"] = mean_error.vertex_mm;
    doc["mean_translation_error_mm"] = mean_error.translation_mm;
    doc["mean_translation_error_at_file_origin_mm"] = mean_error.origin_translation_mm;
    doc["mean_rotation_error_deg"] = mean_error.rotation_deg;
  }
  if (contours_measured > 0) {
    doc["contours_measured"] = contours_measured;
    doc["mean_contour_error_px"] = contour_px_sum / static_cast<double>(contours_measured);
    doc["mean_contour_error_mm"] = contour_mm_sum / static_cast<double>(contours_measured);
  }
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
  sub->add_option("--shard", a->shard,
                  "K/N: predict the K-th (1-based) of N contiguous parts of the frames (--frames or --stride)");
  sub->add_option("--out-poses", a->out_poses,
                  "write the predictions to this shard file (pose-track JSON) instead of the project, which is only "
                  "read; merge the shards with `twinlabel poses merge`");
  sub->add_option("--bop-csv", a->bop_csv,
                  "also write the predictions as a BOP19 results CSV (scene_id = sequence id, im_id = frame, "
                  "obj_id 1, score 1, R row-major, t mm, time s)");
  sub->add_flag("--assume-prototype-frame", a->assume_prototype_frame,
                "for a prototype-frame model and a twin without prototype_from_twin: take the twin's frame as the "
                "prototype's (identity) instead of refusing");
  sub->add_flag("--json", a->json, "print one JSON document");
  *run = [a] { return RunLearned(*a); };
  return sub;
}

}  // namespace twinlabel::app
