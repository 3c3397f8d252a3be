#pragma once
// Proposing keyframes for a sequence: picks the frames (every N, a list, or the keyframe suggestions), gathers each
// frame's starts (the pose network's prediction when a model is given, the frame's tracked pose when stored), runs
// the proposal chain (tracking/keyframe_proposal.h) and stores what it found as pending proposals. Frames that are
// keyframes already are skipped. Shared by `twinlabel propose` and the GUI.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/job.h"
#include "labelling/project_store.h"
#include "tracking/keyframe_proposal.h"

namespace twinlabel {

// Which frames to propose: exactly one of every > 0, a non-empty list, or suggested.
struct ProposalFrameSelection {
  int64_t every = 0;
  std::vector<int64_t> frames;
  bool suggested = false;  // labelling/keyframe_suggestions.h on the stored poses
};

// The frames of `selection` in the sequence, keyframes removed, ascending. Errors on an empty or ambiguous
// selection and on frames outside the sequence.
StatusOr<std::vector<int64_t>> SelectProposalFrames(const ProjectStore& store, const SequenceRecord& sequence,
                                                    const ProposalFrameSelection& selection);

struct ProposeOptions {
  std::string model_path;  // ONNX pose network (empty: none); its card beside it unless card_path is given
  std::string card_path;
  bool use_tracked = true;  // the frame's stored pose as a start
  // Also start from the pose of the last proposal of this run not graded not trusted, when it is at most this many
  // frames before (frames are proposed in order; 0 = off): a network's prediction far off in one frame is then
  // often rescued by its neighbour's pose (bench/propose_e2e.sh, three held-out patients: 80 -> 89.9 % within 1 mm;
  // 92.8 % with the second pass below).
  // Then a second pass, last frame first, proposes each frame graded not trusted again with the pose of the next
  // proposal not graded not trusted (at most this many frames after it) as one more start, so a stretch where the
  // network is far off is reached from both ends; such a proposal's cpu_ms counts both runs. It is an extra start:
  // a frame without a start of its own (no prediction, no tracked pose) is not proposed.
  int neighbour_frames = 30;
  KeyframeProposalOptions chain;
};

// One frame's outcome: the stored proposal, or why there is none.
struct ProposeOutcome {
  int64_t frame = 0;
  bool proposed = false;
  KeyframeProposalRecord proposal;  // with its id when proposed
  std::string error;
};

// Proposes `frames` of the sequence and stores every proposal (one transaction at the end). Progress counts frames.
// Fails on what stops every frame (no video, unreadable model, no start at all); a frame that fails alone is an
// outcome with its error.
StatusOr<std::vector<ProposeOutcome>> ProposeKeyframes(ProjectStore& store, const SequenceRecord& sequence,
                                                       const std::vector<int64_t>& frames, const ProposeOptions& options,
                                                       Job* job = nullptr);

// A proposal's figures as JSON numbers, as stored (ProposalFigures plus the snap's rounds and time).
nlohmann::json ProposalFiguresJson(const KeyframeProposal& proposal);

}  // namespace twinlabel
