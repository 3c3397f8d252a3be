#include "labelling/track_shard.h"

#include <map>

#include "assets/pose_track.h"
#include "labelling/pose_exchange.h"
#include "labelling/record_json.h"

namespace twinlabel {
namespace {

constexpr const char* kFormat = "twinlabel-track-shard-v1";

const char* KindName(TrackTaskKind kind) {
  switch (kind) {
    case TrackTaskKind::kBefore: return "before_first";
    case TrackTaskKind::kInterval: return "interval";
    case TrackTaskKind::kAfter: return "after_last";
  }
  return "interval";
}

TrackTaskKind KindFromName(const std::string& name) {
  if (name == "before_first") return TrackTaskKind::kBefore;
  if (name == "interval") return TrackTaskKind::kInterval;
  if (name == "after_last") return TrackTaskKind::kAfter;
  throw std::invalid_argument("unknown task kind '" + name + "'");
}

nlohmann::json TaskJson(const TrackTaskOutput& o) {
  nlohmann::json arrivals = nlohmann::json::array();
  for (const TrackArrival& a : o.arrivals) {
    nlohmann::json j = ExactPoseJson(a.cam_from_twin);
    j["keyframe"] = a.keyframe;
    j["from_keyframe"] = a.from_keyframe;
    j["residual_mm"] = a.residual_mm;
    arrivals.push_back(std::move(j));
  }
  return {{"kind", KindName(o.task.kind)}, {"key0", o.task.key0},          {"key1", o.task.key1},
          {"first", o.task.first},         {"last", o.task.last},          {"clear_first", o.clear_first},
          {"clear_last", o.clear_last},    {"whole", o.whole},             {"signature", o.signature},
          {"frames", o.poses.size()},      {"gaps", o.gaps.size()},        {"arrivals", std::move(arrivals)}};
}

TrackTaskOutput TaskFromJson(const nlohmann::json& j) {
  TrackTaskOutput o;
  o.task.kind = KindFromName(j.at("kind").get<std::string>());
  o.task.key0 = j.at("key0").get<int64_t>();
  o.task.key1 = j.at("key1").get<int64_t>();
  o.task.first = j.at("first").get<int64_t>();
  o.task.last = j.at("last").get<int64_t>();
  o.clear_first = j.at("clear_first").get<int64_t>();
  o.clear_last = j.at("clear_last").get<int64_t>();
  o.whole = j.at("whole").get<bool>();
  o.signature = j.at("signature").get<std::string>();
  for (const nlohmann::json& a : j.at("arrivals")) {
    TrackArrival arrival;
    arrival.keyframe = a.at("keyframe").get<int64_t>();
    arrival.from_keyframe = a.at("from_keyframe").get<int64_t>();
    arrival.cam_from_twin = ExactPose(a.at("q"), a.at("t"));
    arrival.residual_mm = a.at("residual_mm").get<double>();
    o.arrivals.push_back(arrival);
  }
  return o;
}

}  // namespace

Status WriteTrackShard(const std::string& path, const TrackShard& shard) {
  PoseTrack track;
  track.camera = shard.camera;
  track.fps = shard.fps;
  nlohmann::json gaps = nlohmann::json::array();
  nlohmann::json tasks = nlohmann::json::array();
  size_t frames_total = 0;
  for (const TrackTaskOutput& o : shard.tasks) {
    for (const FramePose& p : o.poses) {
      PoseTrackFrame f;
      f.index = p.frame;
      f.cam_from_twin = p.cam_from_twin;
      f.extra = {{"source", PoseSourceName(p.source)},
                 {"quality", FullQualityJson(p.quality)},
                 {"state", FrameStateName(p)},
                 {"q", QuaternionJson(p.cam_from_twin)}};
      track.frames.push_back(std::move(f));
    }
    for (const TrackGap& g : o.gaps) gaps.push_back({{"first", g.first}, {"last", g.last}, {"reason", g.reason}});
    tasks.push_back(TaskJson(o));
    frames_total += o.poses.size();
  }
  nlohmann::json keyframes = nlohmann::json::array();
  for (const PlanKeyframe& k : shard.keyframes) {
    nlohmann::json j = ExactPoseJson(k.cam_from_twin);
    j["frame"] = k.frame;
    keyframes.push_back(std::move(j));
  }
  track.extra["gaps"] = std::move(gaps);
  nlohmann::json header = ShardIdentityJson(shard.identity, shard.project_path);
  header.update({
      {"format", kFormat},
      {"frame_count", shard.frame_count},
      {"settings_digest", shard.settings_digest},
      {"keyframes", std::move(keyframes)},
      {"shard", {{"index", shard.shard_index + 1}, {"count", shard.shard_count}}},
      {"tasks_in_plan", shard.tasks_in_plan},
      {"tasks", std::move(tasks)},
      {"frames_total", frames_total}});
  if (shard.from != 0 || shard.to != std::numeric_limits<int64_t>::max())
    header["range"] = {{"from", shard.from}, {"to", shard.to}};
  track.extra["track_shard"] = std::move(header);
  return WritePoseTrack(path, track);
}

StatusOr<TrackShard> ReadTrackShard(const std::string& path) {
  StatusOr<PoseTrack> track = ReadShardPoseTrack(path);
  if (!track.ok()) return track.status();
  return ParseTrackShard(path, *track);
}

StatusOr<PoseTrack> ReadShardPoseTrack(const std::string& path) {
  StatusOr<PoseTrack> track = ReadPoseTrack(path);
  if (!track.ok()) {
    return Status::Error("shard file " + path + " is truncated or not a pose-track JSON: " +
                         track.status().message());
  }
  return track;
}

StatusOr<TrackShard> ParseTrackShard(const std::string& path, const PoseTrack& pose_track) {
  const PoseTrack* track = &pose_track;
  if (!track->extra.contains("track_shard")) {
    return Status::Error("shard file " + path +
                         " is a pose track but not the output of `twinlabel track --out-poses` or `twinlabel "
                         "register learned --out-poses` (no \"track_shard\" or \"learned_shard\")");
  }
  const nlohmann::json& doc = track->extra.at("track_shard");
  TrackShard shard;
  shard.camera = track->camera;
  shard.fps = track->fps;
  try {
    const std::string format = doc.at("format").get<std::string>();
    if (format != kFormat) {
      return Status::Error("shard file " + path + " has format '" + format + "'; this build reads " + kFormat);
    }
    shard.identity = ShardIdentityFromJson(doc, &shard.project_path);
    shard.frame_count = doc.at("frame_count").get<int64_t>();
    shard.settings_digest = doc.at("settings_digest").get<std::string>();
    for (const nlohmann::json& k : doc.at("keyframes")) {
      shard.keyframes.push_back({k.at("frame").get<int64_t>(), ExactPose(k.at("q"), k.at("t"))});
    }
    shard.shard_index = doc.at("shard").at("index").get<int>() - 1;
    shard.shard_count = doc.at("shard").at("count").get<int>();
    if (doc.contains("range")) {
      shard.from = doc.at("range").at("from").get<int64_t>();
      shard.to = doc.at("range").at("to").get<int64_t>();
    }
    shard.tasks_in_plan = doc.at("tasks_in_plan").get<int>();
    std::map<int64_t, size_t> task_at;  // clear_first -> task
    std::vector<std::pair<size_t, size_t>> expected;  // frames, gaps per task
    for (const nlohmann::json& t : doc.at("tasks")) {
      shard.tasks.push_back(TaskFromJson(t));
      const TrackTaskOutput& o = shard.tasks.back();
      if (o.clear_first > o.clear_last || o.clear_first < o.task.first || o.clear_last > o.task.last ||
          o.clear_first < shard.from || o.clear_last > shard.to)
        throw std::invalid_argument("task " + std::to_string(o.task.first) + "-" + std::to_string(o.task.last) +
                                    " has a bad frame range");
      if (!task_at.emplace(o.clear_first, shard.tasks.size() - 1).second)
        throw std::invalid_argument("two tasks start at frame " + std::to_string(o.clear_first));
      expected.emplace_back(t.at("frames").get<size_t>(), t.at("gaps").get<size_t>());
    }
    // Frames and gaps go to the task whose range holds them.
    auto owner = [&](int64_t frame, const std::string& what) -> TrackTaskOutput& {
      auto it = task_at.upper_bound(frame);
      if (it == task_at.begin() || frame > shard.tasks[std::prev(it)->second].clear_last)
        throw std::invalid_argument(what + " " + std::to_string(frame) + " lies in no task of the shard");
      return shard.tasks[std::prev(it)->second];
    };
    for (const PoseTrackFrame& f : track->frames) {
      FramePose p;
      p.frame = f.index;
      p.cam_from_twin = ExactPose(f.extra.at("q"), nlohmann::json{f.cam_from_twin.translation.x(),
                                                                 f.cam_from_twin.translation.y(),
                                                                 f.cam_from_twin.translation.z()});
      const std::string source = f.extra.at("source").get<std::string>();
      const std::optional<PoseSource> parsed = PoseSourceFromName(source);
      if (!parsed) throw std::invalid_argument("frame " + std::to_string(f.index) + ": unknown source " + source);
      p.source = *parsed;
      p.quality = QualityFromJson(f.extra.at("quality"));
      owner(f.index, "frame").poses.push_back(p);
    }
    for (const nlohmann::json& g : track->extra.at("gaps")) {
      TrackGap gap{g.at("first").get<int64_t>(), g.at("last").get<int64_t>(), g.at("reason").get<std::string>()};
      TrackTaskOutput& o = owner(gap.first, "gap at frame");
      if (gap.last < gap.first || gap.last > o.clear_last)
        throw std::invalid_argument("gap " + std::to_string(gap.first) + "-" + std::to_string(gap.last) +
                                    " leaves its task");
      o.gaps.push_back(gap);
    }
    size_t frames_total = 0;
    for (size_t i = 0; i < shard.tasks.size(); ++i) {
      const TrackTaskOutput& o = shard.tasks[i];
      if (o.poses.size() != expected[i].first || o.gaps.size() != expected[i].second)
        throw std::invalid_argument("task " + std::to_string(o.task.first) + "-" + std::to_string(o.task.last) +
                                    " lists " + std::to_string(expected[i].first) + " frames and " +
                                    std::to_string(expected[i].second) + " gaps but the file holds " +
                                    std::to_string(o.poses.size()) + " and " + std::to_string(o.gaps.size()));
      frames_total += o.poses.size();
    }
    if (frames_total != doc.at("frames_total").get<size_t>())
      throw std::invalid_argument("the frame count does not add up");
  } catch (const std::exception& e) {  // json type and key errors, and the checks above
    return Status::Error("shard file " + path + " is damaged or incomplete: " + e.what());
  }
  return shard;
}

}  // namespace twinlabel
