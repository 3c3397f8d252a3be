#pragma once
// Planning of a tracking run: the keyframes of a sequence cut its frames into tasks (the open end before the
// first keyframe, each interval between consecutive keyframes, the open end after the last), which shards split
// deterministically.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

enum class TrackTaskKind { kBefore, kInterval, kAfter };

// One unit of tracking work. Keyframe frames themselves are never written.
struct TrackTask {
  TrackTaskKind kind = TrackTaskKind::kInterval;
  int64_t key0 = -1;  // keyframe at the start (kInterval, kAfter); -1 for kBefore
  int64_t key1 = -1;  // keyframe at the end (kInterval, kBefore); -1 for kAfter
  // Frames that get poses, inclusive: (key0, key1) for intervals, [0, key1) before, (key0, last] after.
  int64_t first = 0;
  int64_t last = -1;
  int64_t NumFrames() const { return last >= first ? last - first + 1 : 0; }
};

// A keyframe as planning sees it.
struct PlanKeyframe {
  int64_t frame = 0;
  Rigid3 cam_from_twin;
};

// Tasks for keyframes (any order, unique frames) of a video with frame_count frames, in frame order.
// Tasks with no frames (adjacent keyframes, keyframe at frame 0 or at the end) are left out. Only tasks
// overlapping [range_first, range_last] are returned. Fails for no keyframes or keyframes outside the video.
StatusOr<std::vector<TrackTask>> PlanTrackTasks(const std::vector<PlanKeyframe>& keyframes, int64_t frame_count,
                                                int64_t range_first = 0, int64_t range_last = INT64_MAX);

// The tasks of shard `index` of `count` (0-based): every count-th task of the full plan, starting at `index`,
// so shards are disjoint, cover the plan together and do not depend on the machine or the thread count.
std::vector<TrackTask> ShardTasks(const std::vector<TrackTask>& tasks, int index, int count);

// Parses "K/N" with 1 <= K <= N (the CLI's 1-based shard notation) into a 0-based index and a count.
StatusOr<std::pair<int, int>> ParseShard(const std::string& text);

// A text identifying the inputs of a task (kind, keyframes and their exact poses, frame count, settings):
// a task whose signature is unchanged since it was last written need not be tracked again.
std::string TaskSignature(const TrackTask& task, const std::vector<PlanKeyframe>& keyframes, int64_t frame_count,
                          const std::string& settings);

}  // namespace twinlabel
