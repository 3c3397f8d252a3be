#include "labelling/track_job.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "assets/video_source.h"
#include "labelling/sequence_context.h"
#include "labelling/track_settings_digest.h"
#include "labelling/tracked_poses.h"
#include "tracking/twin_view.h"

namespace twinlabel {
namespace {

using Clock = std::chrono::steady_clock;

// Re-acquisition figures of the passes of one task.
struct PassFigures {
  int64_t reacquisitions = 0;
  int64_t attempts = 0;
  double ms = 0.0;
  int64_t loop_closures = 0;
};

void AddPassFigures(const PropagationResult& pass, PassFigures& figures) {
  figures.reacquisitions += pass.relocalisations;
  figures.attempts += pass.reacquire_attempts;
  figures.ms += pass.reacquire_ms;
  figures.loop_closures += pass.loop_closures;
}

// Frames processed by a task (both directions count for intervals): the unit of progress.
int64_t TaskWork(const TrackTask& t) {
  return t.kind == TrackTaskKind::kInterval ? 2 * (t.key1 - t.key0) : t.NumFrames();
}

// The propagation options of a job on `sequence`: the interpolation limit in seconds becomes frames.
PropagationOptions JobPropagation(const TrackJobOptions& options, const SequenceRecord& sequence) {
  PropagationOptions propagation = options.propagation;
  if (options.max_interpolation_s >= 0 && sequence.fps > 0) {
    propagation.fusion.max_interpolated_frames =
        static_cast<int>(std::floor(options.max_interpolation_s * sequence.fps + 1e-9));
  }
  return propagation;
}

}  // namespace

std::string TrackJobSettingsDigest(const TrackJobOptions& options, const SequenceRecord& sequence) {
  return TrackSettingsDigest(JobPropagation(options, sequence));
}

bool TrackJobOptions::Check() const {
  return from >= 0 && to >= from && shard_count >= 1 && shard_index >= 0 && shard_index < shard_count &&
         threads >= 1 && threads <= 256 && propagation.Check();
}

std::string TrackSignatureKey(int64_t sequence_id, const TrackTask& task) {
  return "tracking.signature." + std::to_string(sequence_id) + "." + std::to_string(task.first) + "-" +
         std::to_string(task.last);
}

StatusOr<TrackJobResult> RunTrackJob(ProjectStore& store, const TrackJobOptions& options, Job* job) {
  if (!options.Check()) {
    return Status::Error("invalid tracking options (range, shard, or threads out of bounds)");
  }
  const auto start_time = Clock::now();
  StatusOr<SequenceRecord> sequence = store.FindSequence(options.sequence);
  if (!sequence.ok()) return sequence.status();
  StatusOr<SequenceContext> context = LoadSequenceContext(store, *sequence, /*open_video=*/true);
  if (!context.ok()) return context.status();
  // Tracking uses every structure's geometry, whatever is shown in the viewer.
  PatientTwin twin = context->twin;
  for (TwinStructure& s : twin.structures) s.visible = true;
  const CameraModel camera = context->camera;
  const VideoInfo video_info = context->video->info();
  context->video.reset();
  if (video_info.width != camera.width || video_info.height != camera.height) {
    return Status::Error("the video is " + std::to_string(video_info.width) + "x" +
                         std::to_string(video_info.height) + " but the sequence's camera is " +
                         std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                         "; check the calibration");
  }
  const int64_t frame_count = video_info.frame_count;

  StatusOr<std::vector<KeyframeRecord>> records = store.ListKeyframes(sequence->id);
  if (!records.ok()) return records.status();
  std::vector<PlanKeyframe> keyframes;
  for (const KeyframeRecord& k : *records) keyframes.push_back({k.frame, k.cam_from_twin});
  StatusOr<std::vector<TrackTask>> plan = PlanTrackTasks(keyframes, frame_count, options.from, options.to);
  if (!plan.ok()) return plan.status().WithContext("sequence '" + sequence->name + "'");
  const std::vector<TrackTask> tasks = ShardTasks(*plan, options.shard_index, options.shard_count);

  // Every keyframe a task starts from must show the twin in the image.
  {
    TwinView view(camera, twin, options.propagation.tracker.view);
    for (const TrackTask& t : tasks) {
      for (int64_t key : {t.key0, t.key1}) {
        if (key < 0) continue;
        for (const PlanKeyframe& k : keyframes) {
          if (k.frame != key) continue;
          const double in_view = view.InViewFraction(k.cam_from_twin);
          view.Render(k.cam_from_twin);
          if (in_view < 0.02 || view.CoveredPixels() < 100.0) {
            return Status::Error("keyframe " + std::to_string(key) + ": the twin projects outside the image (" +
                                 std::to_string(static_cast<int>(100 * in_view)) +
                                 "% of it in view); fix the keyframe pose or the calibration");
          }
        }
      }
    }
  }

  TrackJobResult result;
  result.sequence_id = sequence->id;
  result.sequence_name = sequence->name;
  result.tasks_planned = static_cast<int>(tasks.size());
  const PropagationOptions propagation = JobPropagation(options, *sequence);
  const std::string digest = TrackSettingsDigest(propagation);
  result.keyframes = keyframes;
  result.frame_count = frame_count;
  result.settings_digest = digest;
  result.tasks_in_plan = static_cast<int>(plan->size());
  std::vector<std::string> signatures(tasks.size());
  std::vector<bool> to_run(tasks.size(), true);
  int64_t total_work = 0;
  for (size_t i = 0; i < tasks.size(); ++i) {
    signatures[i] = TaskSignature(tasks[i], keyframes, frame_count, digest);
    const bool whole = tasks[i].first >= options.from && tasks[i].last <= options.to;
    if (!options.force && whole) {
      StatusOr<std::optional<std::string>> stored = store.GetSetting(TrackSignatureKey(sequence->id, tasks[i]));
      if (stored.ok() && stored->has_value() && **stored == signatures[i]) to_run[i] = false;
    }
    if (to_run[i]) total_work += TaskWork(tasks[i]);
  }
  if (job) job->SetTotal(total_work);

  const std::string video_path = store.ResolvePath(sequence->video_path);
  std::vector<TrackTaskReport> reports(tasks.size());
  std::atomic<size_t> next{0};
  std::atomic<bool> cancel{false};
  std::mutex write_mutex;
  std::vector<std::optional<TrackTaskOutput>> collected(tasks.size());
  auto worker = [&]() {
    VideoOpenOptions open_options;
    open_options.cache_bytes = size_t(64) << 20;  // tracking keeps its own frames
    open_options.grey = true;                     // the tracker works on grey: no BGR frame per frame
    std::unique_ptr<VideoSource> video;
    for (size_t i = next++; i < tasks.size(); i = next++) {
      TrackTaskReport& report = reports[i];
      report.task = tasks[i];
      if (!to_run[i]) {
        report.skipped = true;
        continue;
      }
      if (cancel || (job && job->IsCancelRequested())) {
        cancel = true;
        report.failed = true;
        report.message = "cancelled";
        continue;
      }
      const auto t0 = Clock::now();
      try {
        if (!video) {
          StatusOr<std::unique_ptr<VideoSource>> opened = VideoSource::Open(video_path, open_options);
          if (!opened.ok()) throw std::runtime_error(opened.status().WithContext(video_path).message());
          video = std::move(*opened);
        }
        const FrameSource frames = [&video](int64_t index) { return video->Frame(index); };
        PropagationHooks hooks;
        int64_t reported = 0;
        std::atomic<bool> job_cancel{false};
        hooks.cancel = &job_cancel;
        hooks.progress = [&](int64_t done) {
          if (job) {
            job->Advance(done - reported);
            if (job->IsCancelRequested()) job_cancel = true;
          }
          reported = done;
        };
        const TrackTask& t = tasks[i];
        auto pose_of = [&](int64_t key) {
          for (const PlanKeyframe& k : keyframes)
            if (k.frame == key) return k.cam_from_twin;
          throw std::logic_error("keyframe missing from the plan");
        };
        std::vector<PropagatedPose> poses;
        std::vector<TrackArrival> arrivals;
        std::vector<TrackGapSpan> gaps;
        PassFigures stats;
        if (t.kind == TrackTaskKind::kInterval) {
          IntervalTrackingResult r = TrackInterval(frames, t.key0, pose_of(t.key0), t.key1, pose_of(t.key1), camera,
                                                   twin, propagation, hooks);
          if (!r.status.ok()) throw std::runtime_error(r.status.message());
          poses = std::move(r.fusion.poses);
          gaps = r.fusion.gaps;
          AddPassFigures(r.forward, stats);
          AddPassFigures(r.backward, stats);
          arrivals = ArrivalsOfInterval(t.key0, pose_of(t.key0), t.key1, pose_of(t.key1), r.forward.poses,
                                        r.backward.poses, twin.Centroid(),
                                        std::max(1.0, 0.5 * twin.Bounds().Diagonal()));
          if (!r.forward.completed) report.message += "forward stopped: " + r.forward.stop_reason + "; ";
          if (!r.backward.completed) report.message += "backward stopped: " + r.backward.stop_reason + "; ";
        } else {
          const bool after = t.kind == TrackTaskKind::kAfter;
          const int64_t key = after ? t.key0 : t.key1;
          const int64_t end = after ? t.last : t.first;
          StatusOr<OpenEndResult> r =
              TrackOpenEnd(frames, key, pose_of(key), end, camera, twin, propagation, hooks);
          if (!r.ok()) throw std::runtime_error(r.status().message());
          poses = std::move(r->poses);
          gaps = std::move(r->gaps);
          AddPassFigures(r->track, stats);
          if (!r->track.completed) report.message += "stopped: " + r->track.stop_reason + "; ";
        }
        if (job) job->Advance(TaskWork(t) - reported);
        TrackTaskOutput output;
        output.task = t;
        output.signature = signatures[i];
        output.clear_first = std::max(t.first, options.from);
        output.clear_last = std::min(t.last, options.to);
        output.whole = t.first >= options.from && t.last <= options.to;
        output.arrivals = std::move(arrivals);
        for (const PropagatedPose& p : poses) {
          if (p.index < options.from || p.index > options.to) continue;
          output.poses.push_back(ToFramePose(p));
        }
        for (const TrackGapSpan& g : gaps) {
          const int64_t a = std::max(g.first, output.clear_first), b = std::min(g.last, output.clear_last);
          if (a <= b) output.gaps.push_back(TrackGap{a, b, GapReasonName(g.reason)});
        }
        std::lock_guard<std::mutex> lock(write_mutex);
        if (options.collect_outputs) {
          collected[i] = output;
        } else if (Status written = WriteTrackTaskOutput(store, sequence->id, output); !written.ok()) {
          throw std::runtime_error(written.message());
        }
        const std::vector<FramePose>& rows = output.poses;
        const std::vector<TrackGap>& gap_rows = output.gaps;
        report.frames_written = static_cast<int64_t>(rows.size());
        result.reacquisitions += stats.reacquisitions;
        result.reacquire_attempts += stats.attempts;
        result.loop_closures += stats.loop_closures;
        result.reacquire_ms_per_attempt += stats.ms;  // a sum until the end of the run
        for (const TrackGap& g : gap_rows) {
          const int64_t n = g.last - g.first + 1;
          report.frames_lost += n;
          if (g.reason == "no_content") result.num_lost_no_content += n;
          else if (g.reason == "unreached") result.num_lost_unreached += n;
          else result.num_lost_not_found += n;
        }
        for (const FramePose& r : rows) {
          if (r.quality.reacquired) ++result.num_reacquired;
          switch (r.source) {
            case PoseSource::kTrackedForward: ++result.num_forward; break;
            case PoseSource::kTrackedBackward: ++result.num_backward; break;
            case PoseSource::kFused: ++result.num_fused; break;
            default: ++result.num_interpolated; break;
          }
          result.mean_confidence += r.quality.confidence;
        }
      } catch (const std::exception& e) {
        report.failed = true;
        report.message = e.what();
      }
      report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(tasks.size())));
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  int64_t covered = 0;
  for (const TrackTaskReport& r : reports) {
    if (r.skipped) {
      ++result.tasks_skipped;
    } else if (r.failed) {
      ++result.tasks_failed;
    } else {
      ++result.tasks_run;
      covered += r.task.NumFrames();
    }
    result.frames_written += r.frames_written;
  }
  if (result.frames_written > 0) result.mean_confidence /= static_cast<double>(result.frames_written);
  result.reacquire_ms_per_attempt =
      result.reacquire_attempts > 0 ? result.reacquire_ms_per_attempt / static_cast<double>(result.reacquire_attempts)
                                    : 0.0;
  result.tasks = std::move(reports);
  for (std::optional<TrackTaskOutput>& o : collected)
    if (o) result.outputs.push_back(std::move(*o));
  result.seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
  result.frames_per_second = result.seconds > 0 ? static_cast<double>(covered) / result.seconds : 0.0;
  if (cancel || (job && job->IsCancelRequested())) return Status::Error("tracking cancelled");
  return result;
}

}  // namespace twinlabel
