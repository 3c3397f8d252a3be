#pragma once
// What the shard files of `track --out-poses` (labelling/track_shard.h) and `register learned --out-poses`
// (labelling/learned_shard.h) share: the identity of the project and sequence they were made from, and the JSON of
// a stored pose and its quality that gives back the very bits the project stores (the unit quaternion as stored,
// not one recomputed from R; every PoseQuality figure).
#include <nlohmann/json.hpp>

#include <string>

#include "core/rigid3.h"
#include "core/status.h"
#include "labelling/project_store.h"

namespace twinlabel {

// Which project and sequence a shard belongs to. A copy of the project file (on another machine) has the same
// identity; another project, even one made from the same files, does not (creation times in milliseconds).
struct TrackShardIdentity {
  std::string project_created_at;  // project setting "created_at"
  int64_t sequence_id = 0;
  std::string sequence_name;
  std::string sequence_created_at;
  bool operator==(const TrackShardIdentity& o) const {
    return project_created_at == o.project_created_at && sequence_id == o.sequence_id &&
           sequence_name == o.sequence_name && sequence_created_at == o.sequence_created_at;
  }
  bool operator!=(const TrackShardIdentity& o) const { return !(*this == o); }
};

// The identity of `sequence` in the open project.
StatusOr<TrackShardIdentity> ShardIdentityOf(const ProjectStore& store, const SequenceRecord& sequence);

// {"project": {"created_at", "path"}, "sequence": {"id", "name", "created_at"}} of a shard file's header, and back
// (throws nlohmann::json errors on missing keys; `project_path` is optional).
nlohmann::json ShardIdentityJson(const TrackShardIdentity& id, const std::string& project_path);
TrackShardIdentity ShardIdentityFromJson(const nlohmann::json& header, std::string* project_path);

// Why a shard of `id` does not belong to `sequence` of `store`, or "" when it does (the message names the file).
std::string ForeignShardMessage(const ProjectStore& store, const std::string& file, const TrackShardIdentity& id,
                                const std::string& project_path);

// [w, x, y, z] of the stored unit quaternion.
nlohmann::json QuaternionJson(const Rigid3& pose);
// The stored bits of a pose from [w, x, y, z] and [tx, ty, tz] (not re-normalised); throws std::invalid_argument
// when it is not finite or not a unit quaternion.
Rigid3 ExactPose(const nlohmann::json& q, const nlohmann::json& t);
// {"q": [w, x, y, z], "t": [3]}.
nlohmann::json ExactPoseJson(const Rigid3& pose);

// Every figure of PoseQuality (QualityToJson leaves out the disagreement and the re-acquired mark); unknown figures
// are left out. QualityFromJson reads it back (absent = unknown).
nlohmann::json FullQualityJson(const PoseQuality& quality);
PoseQuality QualityFromJson(const nlohmann::json& j);

// Same stored bits: quaternion coefficients, translation, source and every quality figure (NaN equals NaN).
bool SameStoredPose(const FramePose& a, const FramePose& b);

// The first "name=value" item where two ';'-separated digests differ, as "file X, now Y" ("" when equal).
std::string FirstDigestDifference(const std::string& file, const std::string& now);

}  // namespace twinlabel
