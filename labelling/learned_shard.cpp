#include "labelling/learned_shard.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "labelling/pose_exchange.h"

namespace twinlabel {
namespace {

constexpr const char* kFormat = "twinlabel-learned-shard-v1";

std::string Exact(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

}  // namespace

StatusOr<std::string> LearnedInputsDigest(const ProjectStore& store, const SequenceRecord& s) {
  std::string d = "learned-inputs-v1;frame_count=" + std::to_string(s.frame_count) +
                  ";size=" + std::to_string(s.width) + "x" + std::to_string(s.height) + ";fx=" + Exact(s.fx) +
                  ";fy=" + Exact(s.fy) + ";cx=" + Exact(s.cx) + ";cy=" + Exact(s.cy) + ";dist=[";
  for (size_t i = 0; i < s.dist.size(); ++i) d += (i > 0 ? "," : "") + Exact(s.dist[i]);
  d += "];prototype_from_twin=";
  std::optional<Rigid3> prototype_from_twin;
  if (s.twin_id != 0) {
    StatusOr<TwinRecord> twin = store.GetTwin(s.twin_id);
    if (!twin.ok()) return twin.status();
    prototype_from_twin = twin->prototype_from_twin;
  }
  if (prototype_from_twin) {
    const Rigid3& p = *prototype_from_twin;
    d += "q(" + Exact(p.rotation.w()) + "," + Exact(p.rotation.x()) + "," + Exact(p.rotation.y()) + "," +
         Exact(p.rotation.z()) + ")t(" + Exact(p.translation.x()) + "," + Exact(p.translation.y()) + "," +
         Exact(p.translation.z()) + ")";
  } else {
    d += "none";
  }
  return d + ";";
}

std::vector<int64_t> LearnedShardFrames(const std::vector<int64_t>& frames, int index, int count) {
  const size_t n = frames.size(), k = static_cast<size_t>(std::max(1, count));
  const size_t i = static_cast<size_t>(std::clamp(index, 0, static_cast<int>(k) - 1));
  const size_t base = n / k, extra = n % k;
  const size_t begin = i * base + std::min(i, extra);
  const size_t length = base + (i < extra ? 1 : 0);
  return std::vector<int64_t>(frames.begin() + static_cast<std::ptrdiff_t>(begin),
                              frames.begin() + static_cast<std::ptrdiff_t>(begin + length));
}

Status WriteLearnedShard(const std::string& path, const LearnedShard& shard) {
  PoseTrack track;
  track.camera = shard.camera;
  track.fps = shard.fps;
  nlohmann::json frames = nlohmann::json::array();
  for (const LearnedShardPose& p : shard.poses) {
    PoseTrackFrame f;
    f.index = p.pose.frame;
    f.cam_from_twin = p.pose.cam_from_twin;
    nlohmann::json learned = {{"orthonormality", p.orthonormality_error}};
    if (!p.outside_training_range.empty()) learned["outside_training_range"] = p.outside_training_range;
    f.extra = {{"source", PoseSourceName(p.pose.source)},
               {"quality", FullQualityJson(p.pose.quality)},
               {"state", FrameStateName(p.pose)},
               {"q", QuaternionJson(p.pose.cam_from_twin)},
               {"learned", std::move(learned)}};
    track.frames.push_back(std::move(f));
    frames.push_back(p.pose.frame);
  }
  nlohmann::json header = ShardIdentityJson(shard.identity, shard.project_path);
  header.update({{"format", kFormat},
                 {"frame_count", shard.frame_count},
                 {"model",
                  {{"path", shard.model.path}, {"version", shard.model.version}, {"digest", shard.model.digest}}},
                 {"inputs_digest", shard.inputs_digest},
                 {"shard", {{"index", shard.shard_index + 1}, {"count", shard.shard_count}}},
                 {"run_frames", shard.run_frames},
                 {"frames", std::move(frames)},
                 {"frames_total", shard.poses.size()}});
  track.extra["learned_shard"] = std::move(header);
  return WritePoseTrack(path, track);
}

bool IsLearnedShard(const PoseTrack& track) { return track.extra.contains("learned_shard"); }

StatusOr<LearnedShard> ParseLearnedShard(const std::string& path, const PoseTrack& track) {
  if (!IsLearnedShard(track)) {
    return Status::Error("shard file " + path +
                         " is a pose track but not the output of `twinlabel register learned --out-poses` (no "
                         "\"learned_shard\")");
  }
  const nlohmann::json& doc = track.extra.at("learned_shard");
  LearnedShard shard;
  shard.camera = track.camera;
  shard.fps = track.fps;
  try {
    const std::string format = doc.at("format").get<std::string>();
    if (format != kFormat) {
      return Status::Error("shard file " + path + " has format '" + format + "'; this build reads " + kFormat);
    }
    shard.identity = ShardIdentityFromJson(doc, &shard.project_path);
    shard.frame_count = doc.at("frame_count").get<int64_t>();
    shard.model.path = doc.at("model").value("path", "");
    shard.model.version = doc.at("model").value("version", "");
    shard.model.digest = doc.at("model").at("digest").get<std::string>();
    if (shard.model.digest.empty()) throw std::invalid_argument("the model digest is empty");
    shard.inputs_digest = doc.at("inputs_digest").get<std::string>();
    shard.shard_index = doc.at("shard").at("index").get<int>() - 1;
    shard.shard_count = doc.at("shard").at("count").get<int>();
    if (shard.shard_count < 1 || shard.shard_index < 0 || shard.shard_index >= shard.shard_count)
      throw std::invalid_argument("bad shard number");
    shard.run_frames = doc.at("run_frames").get<int64_t>();
    const std::vector<int64_t> listed = doc.at("frames").get<std::vector<int64_t>>();
    for (const PoseTrackFrame& f : track.frames) {
      LearnedShardPose p;
      p.pose.frame = f.index;
      p.pose.cam_from_twin = ExactPose(f.extra.at("q"), nlohmann::json{f.cam_from_twin.translation.x(),
                                                                      f.cam_from_twin.translation.y(),
                                                                      f.cam_from_twin.translation.z()});
      const std::string source = f.extra.at("source").get<std::string>();
      if (PoseSourceFromName(source) != PoseSource::kRegisteredLearned)
        throw std::invalid_argument("frame " + std::to_string(f.index) + " has source '" + source +
                                    "', not registered_learned");
      p.pose.source = PoseSource::kRegisteredLearned;
      p.pose.quality = QualityFromJson(f.extra.at("quality"));
      const nlohmann::json& learned = f.extra.at("learned");
      p.orthonormality_error = learned.at("orthonormality").get<double>();
      if (learned.contains("outside_training_range"))
        p.outside_training_range = learned.at("outside_training_range").get<std::vector<std::string>>();
      shard.poses.push_back(std::move(p));
    }
    // The frames listed in the header are the frames the file holds (a cut or edited file does not add up).
    std::vector<int64_t> held;
    for (const LearnedShardPose& p : shard.poses) held.push_back(p.pose.frame);
    std::vector<int64_t> want = listed;
    std::sort(held.begin(), held.end());
    std::sort(want.begin(), want.end());
    if (held != want || shard.poses.size() != doc.at("frames_total").get<size_t>())
      throw std::invalid_argument("it lists " + std::to_string(listed.size()) + " frames but holds " +
                                  std::to_string(shard.poses.size()) + " other or fewer");
    if (static_cast<int64_t>(shard.poses.size()) > shard.run_frames)
      throw std::invalid_argument("it holds more frames than its run asked for");
  } catch (const std::exception& e) {  // json type and key errors, and the checks above
    return Status::Error("shard file " + path + " is damaged or incomplete: " + e.what());
  }
  return shard;
}

}  // namespace twinlabel
