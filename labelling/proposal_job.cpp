#include "labelling/proposal_job.h"

#include <algorithm>
#include <optional>
#include <set>

#include "labelling/anomaly_check.h"
#include "labelling/keyframe_suggestions.h"
#include "labelling/sequence_context.h"
#include "tracking/pose_network.h"

namespace twinlabel {

StatusOr<std::vector<int64_t>> SelectProposalFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                                    const ProposalFrameSelection& selection) {
  const int chosen = (selection.every > 0) + !selection.frames.empty() + selection.suggested;
  if (chosen != 1) return Status::Error("choose exactly one of --every N, --frames LIST and --suggested");
  std::set<int64_t> frames;
  if (selection.every > 0) {
    for (int64_t f = 0; f < sequence.frame_count; f += selection.every) frames.insert(f);
  } else if (!selection.frames.empty()) {
    for (int64_t f : selection.frames) {
      if (f < 0 || f >= sequence.frame_count)
        return Status::Error("frame " + std::to_string(f) + " is outside sequence '" + sequence.name + "' (" +
                             std::to_string(sequence.frame_count) + " frames)");
      frames.insert(f);
    }
  } else {
    auto samples = LoadPoseSamples(store, sequence);
    if (!samples.ok()) return samples.status();
    for (const KeyframeSuggestion& s : SuggestKeyframes(*samples, sequence.frame_count)) frames.insert(s.frame);
  }
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  for (const KeyframeRecord& k : *keyframes) frames.erase(k.frame);
  return std::vector<int64_t>(frames.begin(), frames.end());
}

nlohmann::json ProposalFiguresJson(const KeyframeProposal& p) {
  const ProposalFigures& f = p.figures;
  return {{"converged", f.converged},
          {"matched_share", f.matched_share},
          {"edge_rms_px", f.edge_rms_px},
          {"edge_rms_before_px", p.snap.rms_before_px},
          {"edge_misfit", f.edge_misfit},
          {"weakest_rotation_sigma_deg", f.weakest_rotation_sigma_deg},
          {"start_spread_mm", f.start_spread_mm},
          {"snaps", f.snaps},
          {"rounds", p.snap.rounds},
          {"moved_mm", TranslationDistance(p.cam_from_twin, p.start_cam_from_twin)},
          {"rotated_deg", RotationDistance(p.cam_from_twin, p.start_cam_from_twin) * 180 / M_PI},
          {"cpu_ms", p.cpu_ms}};
}

StatusOr<std::vector<ProposeOutcome>> ProposeKeyframes(ProjectStore& store, const SequenceRecord& sequence,
                                                       const std::vector<int64_t>& frames, const ProposeOptions& options,
                                                       Job* job) {
  if (!options.chain.Check() || options.neighbour_frames < 0) return Status::Error("invalid proposal options");
  auto ctx = LoadSequenceContext(store, sequence, true);
  if (!ctx.ok()) return ctx.status();
  std::optional<PoseNetwork> network;
  std::optional<FrameStandardiser> standardiser;
  if (!options.model_path.empty()) {
    auto loaded = PoseNetwork::Load(options.model_path, options.card_path);
    if (!loaded.ok()) return loaded.status();
    network.emplace(std::move(*loaded));
    if (network->card().frame == PoseNetworkFrame::kPrototype && !ctx->twin.prototype_from_twin)
      return Status::Error("the model predicts poses in the shape prototype's frame, but the twin of sequence " +
                           sequence.name + " has no prototype_from_twin (register it with `twinlabel register "
                           "canonical` first)");
    auto s = network->MakeStandardiser(ctx->camera);
    if (!s.ok()) return s.status();
    standardiser.emplace(std::move(*s));
  }
  if (!network && !options.use_tracked)
    return Status::Error("no start for the proposals: give a model, or allow the tracked poses");
  if (job) job->SetTotal(static_cast<int64_t>(frames.size()));
  std::vector<ProposeOutcome> outcomes;
  std::vector<KeyframeProposalRecord> records;
  std::optional<std::pair<int64_t, Rigid3>> last_good;  // the last proposal of this run not graded not trusted
  for (int64_t frame : frames) {
    if (job && job->IsCancelRequested()) return CancelledStatus();
    ProposeOutcome out;
    out.frame = frame;
    auto image = ctx->video->Frame(frame);
    std::vector<ProposalStart> starts;
    if (!image.ok()) {
      out.error = image.status().message();
    } else {
      if (network) {
        auto predicted = network->PredictFrame(*standardiser, *image, ctx->twin.prototype_from_twin);
        if (predicted.ok()) starts.push_back({ProposalStartKind::kLearned, predicted->cam_from_twin});
        else out.error = "network: " + predicted.status().message();
      }
      if (options.use_tracked) {
        auto tracked = store.ReadFramePose(sequence.id, frame);
        if (!tracked.ok()) return tracked.status();
        if (tracked->has_value()) starts.push_back({ProposalStartKind::kTracked, (*tracked)->cam_from_twin});
      }
      const bool have_own_start = !starts.empty();
      if (have_own_start && last_good && frame - last_good->first <= options.neighbour_frames)
        starts.push_back({ProposalStartKind::kNeighbour, last_good->second});
      if (starts.empty()) {
        if (out.error.empty()) out.error = network ? "no start" : "no tracked pose (track the sequence or give --model)";
      } else {
        auto p = ProposeKeyframe(*image, ctx->camera, ctx->twin, starts, options.chain);
        if (!p.ok()) {
          out.error = p.status().message();
        } else {
          out.proposed = true;
          out.error.clear();
          if (p->grade != ProposalGrade::kNotTrusted) last_good.emplace(frame, p->cam_from_twin);
          KeyframeProposalRecord& r = out.proposal;
          r.sequence_id = sequence.id;
          r.frame = frame;
          r.cam_from_twin = p->cam_from_twin;
          r.start = ProposalStartKindName(p->start_kind);
          r.grade = ProposalGradeName(p->grade);
          r.figures = ProposalFiguresJson(*p);
          r.reasons = p->reasons;
          records.push_back(r);
        }
      }
    }
    outcomes.push_back(out);
    if (job) {
      job->Advance();
      job->SetStatusText("frame " + std::to_string(frame));
    }
  }
  if (!records.empty()) {
    auto ids = store.AddKeyframeProposals(records);
    if (!ids.ok()) return ids.status();
    size_t k = 0;
    for (ProposeOutcome& o : outcomes)
      if (o.proposed) o.proposal.id = (*ids)[k++];
  }
  return outcomes;
}

}  // namespace twinlabel
