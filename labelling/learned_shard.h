#pragma once
// The output file of one `twinlabel register learned --shard K/N --out-poses FILE` run: a pose-track JSON
// (assets/pose_track.h) whose frames are the shard's predictions as the project would store them (source
// "registered_learned", "quality" with every stored figure, "state", "q" the unit quaternion [w, x, y, z]) plus the
// prediction's own figures under "learned", and whose top level holds "learned_shard": the project's and the
// sequence's identity, the model's identity (file, card version, content digest) in place of the tracking settings
// digest, the digest of the sequence inputs a prediction depends on, the shard (K/N) and its frames. `poses merge`
// (labelling/shard_merge.h) reads it back into the project.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "assets/pose_track.h"
#include "core/camera_model.h"
#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/shard_common.h"

namespace twinlabel {

// Which model made the predictions: `digest` changes with any byte of the ONNX file or of its card.
struct LearnedModelIdentity {
  std::string path;     // as given on the command line (for messages only)
  std::string version;  // the card's "version"
  std::string digest;
};

// One prediction: the pose as stored, and the network's figures that the project does not store.
struct LearnedShardPose {
  FramePose pose;                                   // source kRegisteredLearned
  double orthonormality_error = 0.0;                // |R_raw - R|_F of the network's rotation
  std::vector<std::string> outside_training_range;  // why the prediction lies outside the training data, if it does
};

struct LearnedShard {
  TrackShardIdentity identity;
  std::string project_path;  // where the project was when the shard was made (for messages only)
  CameraModel camera;        // the sequence's camera and frame rate (the pose-track header)
  double fps = 0.0;
  int64_t frame_count = 0;   // the video's frames when predicted
  LearnedModelIdentity model;
  std::string inputs_digest;  // LearnedInputsDigest of the sequence when predicted
  int shard_index = 0;        // 0-based
  int shard_count = 1;
  int64_t run_frames = 0;     // frames asked of the whole run (all shards together)
  std::vector<LearnedShardPose> poses;  // this shard's frames, in the order asked
};

// The sequence inputs a learned prediction depends on besides the video's pixels and the model: the video's frame
// count, the camera (size, intrinsics, distortion; the frame is standardised with them) and the twin's
// prototype_from_twin (cam_from_twin = cam_from_prototype * prototype_from_twin), as
// "learned-inputs-v1;name=value;...".
StatusOr<std::string> LearnedInputsDigest(const ProjectStore& store, const SequenceRecord& sequence);

// The K-th (0-based) of `count` contiguous, nearly equal parts of `frames` (the first parts one longer when the
// count does not divide), so that the parts in order are `frames` again.
std::vector<int64_t> LearnedShardFrames(const std::vector<int64_t>& frames, int index, int count);

// Writes the shard file (atomically, as WritePoseTrack does).
[[nodiscard]] Status WriteLearnedShard(const std::string& path, const LearnedShard& shard);

// True when the pose track read from a file is a learned shard (has "learned_shard").
bool IsLearnedShard(const PoseTrack& track);

// A learned shard from the pose track read from `path`. Refused, naming the file, when it is not a learned shard, of
// an unknown version, or when its frames do not add up (damaged or cut).
StatusOr<LearnedShard> ParseLearnedShard(const std::string& path, const PoseTrack& track);

}  // namespace twinlabel
