// Crash safety of the project file: a child process edits a project through the library and acknowledges each
// committed edit in a file (fdatasync); the parent kills it with SIGKILL at seeded random moments, reopens the
// project, runs SQLite's integrity check and checks that every acknowledged edit is there (and no later one).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <thread>

#include "labelling/edit_commands.h"
#include "labelling/project_store.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::IntegrityCheck;
using testing_util::RandomPose;
using testing_util::TempDir;

constexpr int kNumEdits = 1000;
constexpr int kAckBytes = 7;            // "%06d\n"
constexpr int64_t kPoseBase = 10000;    // per-frame poses of edit n: frames kPoseBase + 8n ... + 7
constexpr int kPosesPerEdit = 8;
constexpr int64_t kFrames = kPoseBase + kPosesPerEdit * kNumEdits;

// Edit n, by n % 8: 0 and 4 set keyframe n; 1 and 5 write 8 tracked poses; 2 and 6 add an anomaly at frame n;
// 3 sets the note of keyframe n - 3; 7 accepts the anomaly of edit n - 5. Each is idempotent, because the edit
// after the last acknowledged one may have been committed without its acknowledgement and is then redone.
int Kind(int n) { return n % 8; }

Rigid3 KeyframePose(int n) {
  std::mt19937 rng(static_cast<uint32_t>(n) * 7919u + 1u);
  return RandomPose(rng);
}

Rigid3 TrackedPose(int n, int i) {
  std::mt19937 rng(static_cast<uint32_t>(n) * 104729u + static_cast<uint32_t>(i) + 17u);
  return RandomPose(rng);
}

std::string NoteOf(int n) { return "note of edit " + std::to_string(n); }

StatusOr<std::optional<AnomalyRecord>> FindAnomaly(ProjectStore& store, int64_t seq, int n) {
  auto all = store.ListAnomalies(seq);
  if (!all.ok()) return all.status();
  for (const AnomalyRecord& a : *all)
    if (a.type == "crash_test" && a.first == n) return std::optional<AnomalyRecord>(a);
  return std::optional<AnomalyRecord>();
}

Status DoEdit(ProjectStore& store, UndoStack& undo, int64_t seq, int n) {
  switch (Kind(n)) {
    case 0:
    case 4:
      return undo.Apply(MakeSetKeyframe(seq, n, KeyframePose(n)));
    case 1:
    case 5: {
      std::vector<FramePose> poses;
      for (int i = 0; i < kPosesPerEdit; ++i) {
        FramePose p;
        p.frame = kPoseBase + kPosesPerEdit * n + i;
        p.cam_from_twin = TrackedPose(n, i);
        p.source = PoseSource::kTrackedForward;
        p.quality.inliers = n;
        poses.push_back(p);
      }
      return store.WriteFramePoses(seq, poses);
    }
    case 2:
    case 6: {
      auto existing = FindAnomaly(store, seq, n);
      if (!existing.ok()) return existing.status();
      if (existing->has_value()) return Status::Ok();
      AnomalyRecord a;
      a.sequence_id = seq;
      a.type = "crash_test";
      a.first = a.last = n;
      a.severity = 1.5;
      a.value = n;
      auto ids = store.AddAnomalies(seq, {a});
      return ids.ok() ? Status::Ok() : ids.status();
    }
    case 3:
      return undo.Apply(MakeSetKeyframeNote(seq, n - 3, NoteOf(n)));
    default: {
      auto target = FindAnomaly(store, seq, n - 5);
      if (!target.ok()) return target.status();
      if (!target->has_value()) return Status::Error("edit " + std::to_string(n) + ": no anomaly to review");
      return store.ReviewAnomaly((*target)->id, ReviewState::kAccepted, NoteOf(n));
    }
  }
}

// The child: edits start..kNumEdits-1, acknowledging each after it returned. Never returns.
[[noreturn]] void RunChild(const std::string& project, const std::string& acks, int start) {
  int code = 0;
  try {
    auto store = ProjectStore::Open(project);
    if (!store.ok()) _exit(3);
    auto seq = (*store)->FindSequence("");
    if (!seq.ok()) _exit(4);
    UndoStack undo(**store);
    const int fd = ::open(acks.c_str(), O_WRONLY | O_APPEND);
    if (fd < 0) _exit(5);
    for (int n = start; n < kNumEdits; ++n) {
      if (Status s = DoEdit(**store, undo, seq->id, n); !s.ok()) {
        if (std::FILE* f = std::fopen((acks + ".error").c_str(), "w")) {
          std::fprintf(f, "edit %d: %s\n", n, s.message().c_str());
          std::fclose(f);
        }
        _exit(6);
      }
      char line[16];
      std::snprintf(line, sizeof(line), "%06d\n", n);
      if (::write(fd, line, kAckBytes) != kAckBytes || ::fdatasync(fd) != 0) _exit(7);
    }
    ::close(fd);
  } catch (...) {
    code = 8;
  }
  _exit(code);
}

off_t FileSize(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? st.st_size : 0;
}

// Complete acknowledgement lines; checks they are 0, 1, 2 ... and drops a torn last line.
int ReadAcks(const std::string& path) {
  const std::string bytes = testing_util::ReadBytes(path);
  const int lines = static_cast<int>(bytes.size() / kAckBytes);
  for (int i = 0; i < lines; ++i) {
    char expected[16];
    std::snprintf(expected, sizeof(expected), "%06d\n", i);
    EXPECT_EQ(bytes.substr(static_cast<size_t>(i) * kAckBytes, kAckBytes), expected) << "acknowledgement " << i;
  }
  if (bytes.size() % kAckBytes != 0) EXPECT_EQ(::truncate(path.c_str(), off_t(lines) * kAckBytes), 0);
  return lines;
}

bool SamePose(const Rigid3& a, const Rigid3& b) {
  return (a.translation - b.translation).norm() < 1e-9 && a.rotation.angularDistance(b.rotation) < 1e-9;
}

// The project as reopened after a kill.
struct Snapshot {
  std::map<int64_t, KeyframeRecord> keyframes;
  std::map<int64_t, FramePose> poses;
  std::map<int64_t, std::vector<AnomalyRecord>> anomalies;  // by first frame
};

// Whether edit n's effect is in the project (`want`: expected present or absent). Returns a description of the
// mismatch, empty when it matches.
std::string CheckEdit(const Snapshot& s, int n, bool want) {
  const std::string tag = "edit " + std::to_string(n) + (want ? " acknowledged but " : " not made but ");
  switch (Kind(n)) {
    case 0:
    case 4: {
      auto it = s.keyframes.find(n);
      const bool present = it != s.keyframes.end() && SamePose(it->second.cam_from_twin, KeyframePose(n));
      if (present != want) return tag + (want ? "keyframe missing or wrong" : "keyframe present");
      return "";
    }
    case 1:
    case 5: {
      int found = 0;
      for (int i = 0; i < kPosesPerEdit; ++i) {
        auto it = s.poses.find(kPoseBase + kPosesPerEdit * n + i);
        if (it != s.poses.end() && SamePose(it->second.cam_from_twin, TrackedPose(n, i)) &&
            it->second.quality.inliers == n)
          ++found;
      }
      if (found != (want ? kPosesPerEdit : 0)) return tag + std::to_string(found) + " of its poses found";
      return "";
    }
    case 2:
    case 6: {
      auto it = s.anomalies.find(n);
      const size_t count = it == s.anomalies.end() ? 0 : it->second.size();
      if (count != (want ? 1u : 0u)) return tag + std::to_string(count) + " anomalies found";
      return "";
    }
    case 3: {
      auto it = s.keyframes.find(n - 3);
      const bool present = it != s.keyframes.end() && it->second.note == NoteOf(n);
      if (present != want) return tag + (want ? "note missing" : "note present");
      return "";
    }
    default: {
      auto it = s.anomalies.find(n - 5);
      const bool present = it != s.anomalies.end() && it->second.size() == 1 &&
                           it->second[0].review == ReviewState::kAccepted && it->second[0].note == NoteOf(n);
      if (present != want) return tag + (want ? "review missing" : "review present");
      return "";
    }
  }
}

TEST(CrashSafety, EveryAcknowledgedEditSurvivesSigkill) {
  TempDir dir;
  const std::string project = dir.File("crash.twinlabel");
  const std::string acks = dir.File("acks.txt");
  {
    auto store = ProjectStore::Create(project);
    ASSERT_TRUE(store.ok()) << store.status().message();
    SequenceRecord s;
    s.video_path = "video.mp4";
    s.frame_count = kFrames;
    ASSERT_TRUE((*store)->AddSequence(s).ok());
  }
  { std::FILE* f = std::fopen(acks.c_str(), "w"); ASSERT_NE(f, nullptr); std::fclose(f); }

  std::mt19937 rng(1207);
  // Kill after 0-40 further acknowledgements plus 0-1500 us, so kills land anywhere in an edit (inside its
  // transaction, between commit and acknowledgement, during the open's WAL recovery, in a checkpoint).
  std::uniform_int_distribution<int> more_acks(0, 40);
  std::uniform_int_distribution<int> extra_us(0, 1500);
  const auto start_time = std::chrono::steady_clock::now();
  int acked = 0, kills = 0, lives = 0, kills_before_first_ack = 0;
  while (acked < kNumEdits) {
    ASSERT_LT(lives, 400) << "no progress";
    ++lives;
    const int target = acked + more_acks(rng);
    const int jitter = extra_us(rng);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) RunChild(project, acks, acked);
    int status = 0;
    bool exited = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (FileSize(acks) / kAckBytes < target) {
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        exited = true;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        FAIL() << "the child made no acknowledgement for 30 s (at " << FileSize(acks) / kAckBytes << ")";
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (!exited) {
      std::this_thread::sleep_for(std::chrono::microseconds(jitter));
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        exited = true;
      } else {
        ASSERT_EQ(::kill(pid, SIGKILL), 0);
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
      }
    }
    if (exited) {
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
          << "child failed with status " << status << ": " << testing_util::ReadBytes(acks + ".error");
    } else if (WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) {
      ++kills;
    } else {
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
          << "child failed with status " << status << ": " << testing_util::ReadBytes(acks + ".error");
    }
    const int now_acked = ReadAcks(acks);
    if (now_acked == acked && !exited) ++kills_before_first_ack;
    ASSERT_GE(now_acked, acked);
    acked = now_acked;

    // Reopen (this recovers the WAL), check integrity and every edit.
    Snapshot snap;
    {
      auto store = ProjectStore::Open(project);
      ASSERT_TRUE(store.ok()) << "after kill " << kills << ": " << store.status().message();
      ASSERT_FALSE((*store)->read_only());
      auto seq = (*store)->FindSequence("");
      ASSERT_TRUE(seq.ok()) << seq.status().message();
      auto keyframes = (*store)->ListKeyframes(seq->id);
      ASSERT_TRUE(keyframes.ok()) << keyframes.status().message();
      for (const KeyframeRecord& k : *keyframes) snap.keyframes[k.frame] = k;
      auto poses = (*store)->ReadFramePoses(seq->id);
      ASSERT_TRUE(poses.ok()) << poses.status().message();
      for (const FramePose& p : *poses) snap.poses[p.frame] = p;
      auto anomalies = (*store)->ListAnomalies(seq->id);
      ASSERT_TRUE(anomalies.ok()) << anomalies.status().message();
      for (const AnomalyRecord& a : *anomalies)
        if (a.type == "crash_test") snap.anomalies[a.first].push_back(a);
    }
    ASSERT_EQ(IntegrityCheck(project), "ok") << "after kill " << kills;
    for (int n = 0; n < kNumEdits; ++n) {
      if (n == acked) continue;  // may have been committed just before the kill
      const std::string mismatch = CheckEdit(snap, n, n < acked);
      ASSERT_TRUE(mismatch.empty()) << mismatch << " (after kill " << kills << ", " << acked << " acknowledged)";
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  EXPECT_EQ(acked, kNumEdits);
  EXPECT_GE(kills, 20);
  std::printf("[ figures  ] crash safety: %d edits acknowledged over %d child processes, %d SIGKILLs "
              "(%d before the first acknowledgement), %.1f s\n",
              acked, lives, kills, kills_before_first_ack, seconds);
  std::printf("[ figures  ] crash safety: integrity_check ok and all acknowledged edits present after every kill\n");
}

}  // namespace
}  // namespace twinlabel
