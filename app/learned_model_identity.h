#pragma once
// The identity of a pose network as `register learned --out-poses` records it in its shard file and `poses merge
// --model` checks it: the model file as given, its card's version, and a digest of the ONNX file's and the card's
// bytes (64-bit FNV-1a, as hex), so that any change of either makes another model.
#include <string>

#include "core/status.h"
#include "labelling/learned_shard.h"

namespace twinlabel::app {

// card_path empty: the model's default card (tracking/pose_network.h DefaultCardPath). Fails, naming the file, when
// either cannot be read.
StatusOr<LearnedModelIdentity> IdentifyLearnedModel(const std::string& model_path, const std::string& card_path);

}  // namespace twinlabel::app
