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
  std::vector<ProposeOutcome> outcomes(frames.size());
  // Per outcome: its starts (own and the earlier neighbour's) and the chain's result, for the second pass.
  std::vector<std::vector<ProposalStart>> starts_of(frames.size());
  std::vector<std::optional<KeyframeProposal>> results(frames.size());
  auto run_chain = [&](size_t i, const cv::Mat& image) {
    auto p = ProposeKeyframe(image, ctx->camera, ctx->twin, starts_of[i], options.chain);
    if (!p.ok()) {
      if (!results[i]) outcomes[i].error = p.status().message();  // a second run that fails keeps the first
      return;
    }
    if (results[i]) p->cpu_ms += results[i]->cpu_ms;  // a second run's proposal costs both runs
    outcomes[i].proposed = true;
    outcomes[i].error.clear();
    results[i] = std::move(*p);
  };
  std::optional<std::pair<int64_t, Rigid3>> last_good;  // the last proposal of this run not graded not trusted
  for (size_t i = 0; i < frames.size(); ++i) {
    if (job && job->IsCancelRequested()) return CancelledStatus();
    const int64_t frame = frames[i];
    ProposeOutcome& out = outcomes[i];
    out.frame = frame;
    auto image = ctx->video->Frame(frame);
    std::vector<ProposalStart>& starts = starts_of[i];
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
        run_chain(i, *image);
        if (results[i] && results[i]->grade != ProposalGrade::kNotTrusted) last_good.emplace(frame, results[i]->cam_from_twin);
      }
    }
    if (job) {
      job->Advance();
      job->SetStatusText("frame " + std::to_string(frame));
    }
  }
  // Second pass, last frame first: a proposal graded not trusted is proposed again with the pose of the next
  // proposal not graded not trusted (at most neighbour_frames after it) as one more start, so a stretch where the
  // network is far off is reached from both of its ends.
  if (options.neighbour_frames > 0) {
    auto second_look = [](const KeyframeProposal& p) { return p.grade == ProposalGrade::kNotTrusted; };
    const auto again = std::count_if(results.begin(), results.end(),
                                     [&](const std::optional<KeyframeProposal>& r) { return r && second_look(*r); });
    if (job) job->SetTotal(static_cast<int64_t>(frames.size()) + again);
    std::optional<std::pair<int64_t, Rigid3>> next_good;
    for (size_t k = frames.size(); k-- > 0;) {
      if (!results[k]) continue;
      if (second_look(*results[k])) {
        if (job && job->IsCancelRequested()) return CancelledStatus();
        if (next_good && next_good->first - frames[k] <= options.neighbour_frames) {
          auto image = ctx->video->Frame(frames[k]);  // read in the first pass; if not now, the first proposal stays
          if (image.ok()) {
            starts_of[k].push_back({ProposalStartKind::kNeighbour, next_good->second});
            run_chain(k, *image);
          }
        }
        if (job) {
          job->Advance();
          job->SetStatusText("frame " + std::to_string(frames[k]) + " (from the next proposal)");
        }
      }
      if (results[k]->grade != ProposalGrade::kNotTrusted) next_good.emplace(frames[k], results[k]->cam_from_twin);
    }
  }
  std::vector<KeyframeProposalRecord> records;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!results[i]) continue;
    const KeyframeProposal& p = *results[i];
    KeyframeProposalRecord& r = outcomes[i].proposal;
    r.sequence_id = sequence.id;
    r.frame = frames[i];
    r.cam_from_twin = p.cam_from_twin;
    r.start = ProposalStartKindName(p.start_kind);
    r.grade = ProposalGradeName(p.grade);
    r.figures = ProposalFiguresJson(p);
    r.reasons = p.reasons;
    records.push_back(r);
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
