#include "tracking/track_plan.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace twinlabel {

StatusOr<std::vector<TrackTask>> PlanTrackTasks(const std::vector<PlanKeyframe>& keyframes, int64_t frame_count,
                                                int64_t range_first, int64_t range_last) {
  if (keyframes.empty()) {
    return Status::Error("no keyframes: align the twin on at least one frame first (twinlabel keyframes import)");
  }
  if (frame_count <= 0) return Status::Error("the video has no frames");
  std::vector<int64_t> frames;
  for (const PlanKeyframe& k : keyframes) {
    if (k.frame < 0 || k.frame >= frame_count) {
      return Status::Error("keyframe " + std::to_string(k.frame) + " is outside the video (frames 0.." +
                           std::to_string(frame_count - 1) + ")");
    }
    frames.push_back(k.frame);
  }
  std::sort(frames.begin(), frames.end());
  if (std::adjacent_find(frames.begin(), frames.end()) != frames.end()) {
    return Status::Error("duplicate keyframe frames");
  }
  if (range_first > range_last) {
    return Status::Error("empty frame range " + std::to_string(range_first) + ".." + std::to_string(range_last));
  }
  std::vector<TrackTask> all;
  TrackTask before;
  before.kind = TrackTaskKind::kBefore;
  before.key1 = frames.front();
  before.first = 0;
  before.last = frames.front() - 1;
  all.push_back(before);
  for (size_t i = 0; i + 1 < frames.size(); ++i) {
    TrackTask t;
    t.kind = TrackTaskKind::kInterval;
    t.key0 = frames[i];
    t.key1 = frames[i + 1];
    t.first = frames[i] + 1;
    t.last = frames[i + 1] - 1;
    all.push_back(t);
  }
  TrackTask after;
  after.kind = TrackTaskKind::kAfter;
  after.key0 = frames.back();
  after.first = frames.back() + 1;
  after.last = frame_count - 1;
  all.push_back(after);
  std::vector<TrackTask> out;
  for (const TrackTask& t : all) {
    if (t.NumFrames() == 0) continue;
    if (t.last < range_first || t.first > range_last) continue;
    out.push_back(t);
  }
  return out;
}

std::vector<TrackTask> ShardTasks(const std::vector<TrackTask>& tasks, int index, int count) {
  std::vector<TrackTask> out;
  if (count <= 0 || index < 0 || index >= count) return out;
  for (size_t i = static_cast<size_t>(index); i < tasks.size(); i += static_cast<size_t>(count)) {
    out.push_back(tasks[i]);
  }
  return out;
}

StatusOr<std::pair<int, int>> ParseShard(const std::string& text) {
  int k = 0, n = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n) {
    return Status::Error("--shard must be K/N with 1 <= K <= N (e.g. 1/4), got \"" + text + "\"");
  }
  return std::make_pair(k - 1, n);
}

std::string TaskSignature(const TrackTask& task, const std::vector<PlanKeyframe>& keyframes, int64_t frame_count,
                          const std::string& settings) {
  std::ostringstream s;
  s.precision(17);
  s << "v1|" << static_cast<int>(task.kind) << "|" << task.first << "-" << task.last << "|n" << frame_count;
  for (int64_t key : {task.key0, task.key1}) {
    if (key < 0) continue;
    for (const PlanKeyframe& k : keyframes) {
      if (k.frame != key) continue;
      const Rigid3& p = k.cam_from_twin;
      s << "|k" << key << ":" << p.rotation.w() << "," << p.rotation.x() << "," << p.rotation.y() << ","
        << p.rotation.z() << "," << p.translation.x() << "," << p.translation.y() << "," << p.translation.z();
    }
  }
  s << "|" << settings;
  return s.str();
}

}  // namespace twinlabel
