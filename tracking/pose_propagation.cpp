#include "tracking/pose_propagation.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <set>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/log.h"

namespace twinlabel {
namespace {

cv::Mat Grey(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// The images the tracker works on: grey, reduced by an integer factor when the video is wider than
// max_tracking_width (camera scaled to match). Frames already reduced pass through.
class TrackingFrames {
 public:
  TrackingFrames(const CameraModel& camera, int max_width) : camera_(camera) {
    while (max_width > 0 && camera.width / factor_ > max_width) factor_ *= 2;
    if (factor_ > 1) {
      const int w = std::max(1, static_cast<int>(std::lround(static_cast<double>(camera.width) / factor_)));
      const int h = std::max(1, static_cast<int>(std::lround(static_cast<double>(camera.height) / factor_)));
      camera_ = camera.Scaled(static_cast<double>(w) / camera.width, static_cast<double>(h) / camera.height);
    }
  }
  const CameraModel& camera() const { return camera_; }
  // Video pixels per tracked pixel (reprojection errors are reported in video pixels).
  double factor() const { return static_cast<double>(factor_); }
  cv::Mat Prepare(const cv::Mat& image) const {
    cv::Mat grey = Grey(image);
    if (factor_ == 1 || (grey.cols == camera_.width && grey.rows == camera_.height)) return grey;
    cv::Mat reduced;
    cv::resize(grey, reduced, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_AREA);
    return reduced;
  }

 private:
  CameraModel camera_;
  int factor_ = 1;
};

// Grey frames of [lo, hi] for a pass in decreasing order: frames already decoded are kept (up to a cap); a
// missing frame is loaded with the chunk of frames below it, decoded in increasing order.
class ReverseFrameCache {
 public:
  ReverseFrameCache(const FrameSource& source, const TrackingFrames& prepare, int64_t lo, int64_t hi, int max_frames)
      : source_(source), prepare_(prepare), lo_(lo), hi_(hi), max_frames_(std::max(1, max_frames)) {}

  void Put(int64_t index, const cv::Mat& grey) {
    if (index < lo_ || index > hi_ || index <= hi_ - max_frames_) return;
    frames_[index] = grey;
  }

  StatusOr<cv::Mat> Get(int64_t index) {
    auto it = frames_.find(index);
    if (it != frames_.end()) {
      cv::Mat out = it->second;
      frames_.erase(frames_.upper_bound(index), frames_.end());  // a decreasing pass needs nothing above
      return out;
    }
    frames_.clear();
    const int64_t first = std::max(lo_, index - max_frames_ + 1);
    for (int64_t i = first; i <= index; ++i) {
      StatusOr<cv::Mat> frame = source_(i);
      if (!frame.ok()) return frame.status();
      frames_[i] = prepare_.Prepare(*frame);
    }
    return frames_[index];
  }

 private:
  const FrameSource& source_;
  const TrackingFrames& prepare_;
  int64_t lo_, hi_;
  int max_frames_;
  std::map<int64_t, cv::Mat> frames_;
};

// A pose as "qw qx qy qz tx ty tz" for the trace log.
std::string PoseText(const Rigid3& pose) {
  const Eigen::Quaterniond& q = pose.rotation;
  const Eigen::Vector3d& t = pose.translation;
  char text[160];
  std::snprintf(text, sizeof(text), "%.6f %.6f %.6f %.6f %.4f %.4f %.4f", q.w(), q.x(), q.y(), q.z(), t.x(), t.y(),
                t.z());
  return text;
}

PropagationOptions WithTwinPivot(PropagationOptions options, const PatientTwin& twin) {
  options.fusion.pivot_in_twin = twin.Centroid();
  options.fusion.twin_radius_mm = std::max(1.0, 0.5 * twin.Bounds().Diagonal());
  return options;
}

}  // namespace

bool PropagationOptions::Check() const {
  return tracker.Check() && fusion.Check() && min_confidence >= 0 && min_confidence <= 1 && max_lost_frames >= 0 &&
         max_cached_frames >= 1 && max_tracking_width >= 0 && max_reacquire_stride >= 1 && max_backfill_frames >= 0 && backfill_min_contrast >= 0 &&
         track_across_gap_frames >= 0 && loop_closure_every >= 0 &&
         loop_closure_min_mm >= 0 && loop_closure_max_mm > loop_closure_min_mm && loop_closure_sigmas >= 0 &&
         content.Check() && database.Check() && overlay.Check();
}

TrackingMemory::TrackingMemory(const CameraModel& camera, const PatientTwin& twin, const PropagationOptions& options)
    : database_(TrackingFrames(camera, options.max_tracking_width).camera(), twin, options.database),
      overlay_(TrackingFrames(camera, options.max_tracking_width).camera().width,
               TrackingFrames(camera, options.max_tracking_width).camera().height, options.overlay) {}

namespace {

// After a loss: local relocalisation around the last pose while the loss is short (lost_run frames so far), then
// the view database with no prior, less often as the loss goes on (content_run: lost frames with content so far).
// A verified database pose restarts the tracker there.
StatusOr<TrackedPose> Recover(FeatureTracker& tracker, const cv::Mat& image, int64_t index, int lost_run,
                              int content_run, TrackingMemory* memory, const cv::Mat& excluded,
                              const PropagationOptions& options,
                              PropagationResult& result) {
  std::string why;
  if (lost_run <= options.max_lost_frames) {
    StatusOr<TrackedPose> local = tracker.Relocalise(image, index);
    if (local.ok() && local->quality.confidence >= options.min_confidence) return local;
    why = local.ok() ? "relocalised with confidence " + std::to_string(local->quality.confidence)
                     : local.status().message();
  }
  if (!memory) return Status::Error(why.empty() ? "lost" : why);
  const int stride = content_run <= 10 ? 1 : std::min(content_run <= 40 ? 2 : options.max_reacquire_stride,
                                                      options.max_reacquire_stride);
  if (content_run % stride != 0) return Status::Error("frame " + std::to_string(index) + ": not searched (long loss)");
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<Reacquisition> found = memory->database().Reacquire(image, excluded);
  result.reacquire_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++result.reacquire_attempts;
  if (!found.ok()) return Status::Error("frame " + std::to_string(index) + ": " + found.status().message());
  // Resume from the refined matches (the view's appearance) when there are enough, else from fresh features.
  Status started = tracker.Resume(image, found->cam_from_twin, found->points, /*keep_motion=*/false,
                                  found->contrast);
  if (!started.ok()) started = tracker.Start(image, found->cam_from_twin, found->contrast);
  if (!started.ok()) return Status::Error("frame " + std::to_string(index) + ": re-acquired but " + started.message());
  tracker.SetExcluded(excluded);
  TrackedPose out;
  out.index = index;
  out.cam_from_twin = found->cam_from_twin;
  out.quality = TrackingQuality(found->matches, found->inliers, found->median_px, found->visible_fraction,
                                options.tracker);
  out.quality.relocalised = true;
  out.quality.contrast = found->contrast;
  ++result.reacquisitions;
  return out;
}

// Spreads the correction a pose needed at frame `at` (closure = tracked * correction, about the twin's pivot) over
// the poses of this pass since `from` (the last restart: the start or an earlier re-acquisition or closure),
// growing linearly from none at `from` to all of it at `at`: the drift built up along the way.
void SpreadCorrection(std::vector<TrackedPose>& poses, int64_t from, int64_t at, const Rigid3& tracked,
                      const Rigid3& closure, const Eigen::Vector3d& pivot_in_twin) {
  const Rigid3 pivot(Eigen::Quaterniond::Identity(), pivot_in_twin);
  const Rigid3 correction = pivot.Inverse() * tracked.Inverse() * closure * pivot;
  const double span = static_cast<double>(std::llabs(at - from));
  if (span <= 0) return;
  for (auto it = poses.rbegin(); it != poses.rend(); ++it) {
    const double done = static_cast<double>(std::llabs(it->index - from));
    const bool between = (it->index - from) * (at - from) > 0 && done < span;
    if (!between) break;
    const Rigid3 partial = InterpolateScrew(Rigid3::Identity(), correction, done / span);
    it->cam_from_twin = it->cam_from_twin * pivot * partial * pivot.Inverse();
  }
}

// Loop closure on a tracked frame: when a keyframe view matches and its pose differs from the tracked one by more
// than the noise of a match, the tracker resumes from the match (the keyframe view's appearance) and the correction
// is spread back over the poses since the last restart. Returns whether the pose was replaced.
bool CloseLoop(FeatureTracker& tracker, const cv::Mat& image, TrackedPose& pose, int64_t keyframe,
               int64_t last_restart, TrackingMemory& memory, const cv::Mat& excluded, const PatientTwin& twin,
               const PropagationOptions& options, PropagationResult& result) {
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<Reacquisition> closure = memory.database().MatchKeyframe(image, keyframe, pose.cam_from_twin, excluded);
  result.loop_closure_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++result.loop_closure_attempts;
  if (!closure.ok()) return false;
  const double moved = PoseDifferenceMm(closure->cam_from_twin, pose.cam_from_twin, twin.Centroid(),
                                        std::max(1.0, 0.5 * twin.Bounds().Diagonal()));
  if (moved <= std::max(options.loop_closure_min_mm, options.loop_closure_sigmas * closure->sigma_mm) ||
      moved >= options.loop_closure_max_mm)
    return false;
  // Resuming replaces the tracker's features; when it fails the tracker goes on as it was.
  if (!tracker.Resume(image, closure->cam_from_twin, closure->points, /*keep_motion=*/true, closure->contrast).ok())
    return false;
  SpreadCorrection(result.poses, last_restart, pose.index, pose.cam_from_twin, closure->cam_from_twin,
                   twin.Centroid());
  pose.cam_from_twin = closure->cam_from_twin;
  pose.quality.relocalised = true;
  ++result.loop_closures;
  return true;
}

// Back-fill after a re-acquisition at `image` / `pose` (with its contrast as measured against the view): a fresh
// tracker started there steps back through the lost frames (`lost`: index and tracking image, in stepping order;
// an empty image marks a frame without content) from the nearest one, while each step reaches min_confidence. A
// run of frames without content (at most track_across_gap_frames: longer ones are never kept) is crossed as the
// main tracker crosses it, by spanning the motion model over it. Returns the poses, nearest to the re-acquisition
// first.
std::vector<TrackedPose> BackFill(const cv::Mat& image, const TrackedPose& pose,
                                  const std::deque<std::pair<int64_t, cv::Mat>>& lost, const CameraModel& camera,
                                  const PatientTwin& twin, const cv::Mat& excluded, const PropagationOptions& options) {
  std::vector<TrackedPose> filled;
  FeatureTrackerOptions back_options = options.tracker;
  back_options.min_contrast = options.backfill_min_contrast;
  FeatureTracker back(camera, twin, back_options);
  if (!excluded.empty()) back.SetExcluded(excluded);
  if (!back.Start(image, pose.cam_from_twin, pose.quality.contrast).ok()) return filled;
  int gap = 0;  // frames without content stepped over since the last image
  for (auto it = lost.rbegin(); it != lost.rend(); ++it) {
    if (it->second.empty()) {
      ++gap;
      continue;
    }
    if (gap > 0) back.SkipFrames(gap);
    gap = 0;
    StatusOr<TrackedPose> step = back.Step(it->second, it->first);
    // The confidence falls with the contrast below good_contrast; a back-fill step is judged by the track's own
    // health (the confidence before that scaling) down to backfill_min_contrast, and keeps its lower confidence.
    const double contrast_scale =
        step.ok() ? std::clamp(step->quality.contrast / options.tracker.good_contrast, 0.0, 1.0) : 0.0;
    if (!step.ok() || contrast_scale <= 0 || step->quality.confidence / contrast_scale < options.min_confidence) {
      if (Log().should_log(spdlog::level::trace))
        Log().trace("back-fill ends at frame {}: {}", it->first,
                    step.ok() ? "confidence " + std::to_string(step->quality.confidence) : step.status().message());
      break;
    }
    filled.push_back(*step);
  }
  return filled;
}

}  // namespace

PropagationResult Propagate(const FrameSource& frames, int64_t start, int64_t end, const Rigid3& start_pose,
                            const CameraModel& camera, const PatientTwin& twin, const PropagationOptions& options,
                            const PropagationHooks& hooks, TrackingMemory* memory) {
  if (!options.Check()) throw std::invalid_argument("Propagate: invalid PropagationOptions");
  PropagationResult result;
  if (start == end) {
    result.completed = true;
    return result;
  }
  std::unique_ptr<TrackingMemory> own_memory;
  if (options.reacquire && !memory) {
    own_memory = std::make_unique<TrackingMemory>(camera, twin, options);
    memory = own_memory.get();
  }
  if (!options.reacquire) memory = nullptr;
  const TrackingFrames prepare(camera, options.max_tracking_width);
  StatusOr<cv::Mat> first = frames(start);
  if (!first.ok()) {
    result.stop_reason = first.status().message();
    return result;
  }
  FeatureTracker tracker(prepare.camera(), twin, options.tracker);
  const cv::Mat first_image = prepare.Prepare(*first);
  cv::Mat excluded;  // the learned overlay mask in use
  if (memory && options.mask_static_overlay) {
    excluded = memory->overlay().Mask();
    tracker.SetExcluded(excluded);
  }
  if (Status started = tracker.Start(first_image, start_pose); !started.ok()) {
    result.stop_reason = "frame " + std::to_string(start) + ": " + started.message();
    return result;
  }
  if (memory) {
    memory->overlay().Break();
    if (options.mask_static_overlay) memory->overlay().Add(first_image);
    memory->database().AddView(first_image, start_pose, start, /*keyframe=*/true, excluded);
  }
  const int64_t step = end > start ? 1 : -1;
  bool tracking = true;
  int lost_run = 0;     // consecutive frames without a pose
  int content_run = 0;  // of which with content
  int since_closure = 0;  // tracked frames since the last loop-closure attempt
  int64_t last_restart = start;  // the start, or the last frame the tracker restarted at (re-acquisition, closure)
  std::deque<std::pair<int64_t, cv::Mat>> lost_images;  // the current loss's frames (empty: no content), for back-fill
  int no_content_run = 0;  // consecutive frames without content in the current loss
  int64_t done = 0;
  for (int64_t i = start + step;; i += step) {
    if (hooks.cancel && hooks.cancel->load()) {
      result.cancelled = true;
      result.stop_reason = "cancelled";
      return result;
    }
    StatusOr<cv::Mat> image = frames(i);
    if (!image.ok()) {
      result.stop_reason = image.status().message();
      return result;
    }
    const cv::Mat tracked_image = prepare.Prepare(*image);
    bool has_content = true;
    if (memory) {
      const FrameContent content = MeasureFrameContent(tracked_image, options.content);
      has_content = ClassifyFrameContent(content, options.content) == FrameContentClass::kContent;
      if (!has_content) {
        memory->overlay().Break();
      } else if (options.mask_static_overlay) {
        memory->overlay().Add(tracked_image);
        if (memory->overlay().Mask().data != excluded.data) {
          excluded = memory->overlay().Mask();
          tracker.SetExcluded(excluded);
        }
      }
    }
    StatusOr<TrackedPose> pose = Status::Error("frame " + std::to_string(i) + ": no content (black or blank)");
    if (has_content) {
      if (tracking) {
        pose = tracker.Step(tracked_image, i);
      } else {
        // A loss made only of frames without content (a short black or blank insert) left the tracker as it was:
        // its features are first tracked across the gap from the last image, with the motion spanning the gap.
        if (memory && lost_run > 0 && content_run == 0 && lost_run <= options.track_across_gap_frames) {
          tracker.SkipFrames(lost_run);
          pose = tracker.Step(tracked_image, i);
          if (pose.ok() && pose->quality.confidence < options.min_confidence)
            pose = Status::Error("frame " + std::to_string(i) + ": tracked across the gap with confidence " +
                                 std::to_string(pose->quality.confidence));
        }
        if (!pose.ok())
          pose = Recover(tracker, tracked_image, i, lost_run + 1, content_run + 1, memory, excluded, options, result);
      }
    }
    if (pose.ok()) pose->quality.median_reprojection_px *= prepare.factor();
    // A verified re-acquisition is accepted whatever its confidence; tracked steps must reach min_confidence.
    const bool accepted =
        pose.ok() && (pose->quality.confidence >= options.min_confidence || (memory && pose->quality.relocalised));
    if (Log().should_log(spdlog::level::trace)) {
      // One line per frame and direction (TWINLABEL_LOG=trace): what a loss on a real recording was made of.
      if (pose.ok())
        Log().trace("track {} frame {}: {} conf {:.3f} inliers {}/{} median {:.2f} px pose {}",
                    step > 0 ? "fwd" : "bwd", i, accepted ? (pose->quality.relocalised ? "reacquired" : "tracked") : "rejected",
                    pose->quality.confidence, pose->quality.inliers, pose->quality.features,
                    pose->quality.median_reprojection_px, PoseText(pose->cam_from_twin));
      else
        Log().trace("track {} frame {}: lost ({})", step > 0 ? "fwd" : "bwd", i, pose.status().message());
    }
    if (accepted) {
      if (pose->quality.relocalised) {
        ++result.relocalisations;
        last_restart = i;
        if (memory && options.max_backfill_frames > 0 && !lost_images.empty()) {
          const std::vector<TrackedPose> filled = BackFill(tracked_image, *pose, lost_images,
                                                           prepare.camera(), twin, excluded, options);
          std::set<int64_t> found;
          for (auto it = filled.rbegin(); it != filled.rend(); ++it) {  // in stepping order, before this pose
            TrackedPose p = *it;
            p.quality.median_reprojection_px *= prepare.factor();
            result.poses.push_back(p);
            found.insert(p.index);
            if (Log().should_log(spdlog::level::trace))
              Log().trace("track {} frame {}: backfilled conf {:.3f} inliers {}/{} median {:.2f} px pose {}",
                          step > 0 ? "fwd" : "bwd", p.index, p.quality.confidence, p.quality.inliers,
                          p.quality.features, p.quality.median_reprojection_px, PoseText(p.cam_from_twin));
          }
          result.lost.erase(std::remove_if(result.lost.begin(), result.lost.end(),
                                           [&found](const LostFrame& l) { return found.count(l.index) > 0; }),
                            result.lost.end());
          result.lost_frames -= static_cast<int>(found.size());
          result.backfilled += static_cast<int>(found.size());
        }
      } else if (memory && options.loop_closure_every > 0 && ++since_closure >= options.loop_closure_every) {
        since_closure = 0;
        if (CloseLoop(tracker, tracked_image, *pose, start, last_restart, *memory, excluded, twin, options, result))
          last_restart = i;
      }
      result.poses.push_back(*pose);
      tracking = true;
      lost_run = 0;
      content_run = 0;
      no_content_run = 0;
      lost_images.clear();
      if (memory && !pose->quality.relocalised && memory->database().WantsView(i, pose->quality.confidence))
        memory->database().AddView(tracked_image, pose->cam_from_twin, i, /*keyframe=*/false, excluded,
                                   pose->quality.contrast);
    } else {
      ++result.lost_frames;
      ++lost_run;
      if (has_content) ++content_run;
      // Back-fill crosses a short insert without content (kept as empty images) as the tracker does, never a
      // longer one: only the frames after it are kept.
      if (memory && options.max_backfill_frames > 0) {
        if (has_content) {
          no_content_run = 0;
          lost_images.emplace_back(i, tracked_image.clone());  // the source may reuse its buffer
        } else if (++no_content_run > options.track_across_gap_frames) {
          lost_images.clear();
        } else {
          lost_images.emplace_back(i, cv::Mat());
        }
        if (static_cast<int>(lost_images.size()) > options.max_backfill_frames) lost_images.pop_front();
        while (!lost_images.empty() && lost_images.front().second.empty()) lost_images.pop_front();
      }
      tracking = false;
      result.lost.push_back({i, has_content ? GapReason::kNotFound : GapReason::kNoContent});
      if (!memory && lost_run > options.max_lost_frames) {
        result.stop_reason = pose.ok() ? "frame " + std::to_string(i) + ": confidence " +
                                             std::to_string(pose->quality.confidence) + " below threshold"
                                       : pose.status().message();
        return result;
      }
    }
    ++done;
    if (hooks.progress) hooks.progress(done);
    if (i == end) break;
  }
  result.completed = true;
  return result;
}

IntervalTrackingResult TrackInterval(const FrameSource& frames, int64_t k0, const Rigid3& pose0, int64_t k1,
                                     const Rigid3& pose1, const CameraModel& camera, const PatientTwin& twin,
                                     const PropagationOptions& raw_options, const PropagationHooks& hooks) {
  if (k1 <= k0) throw std::invalid_argument("TrackInterval: k1 must be greater than k0");
  const PropagationOptions options = WithTwinPivot(raw_options, twin);
  IntervalTrackingResult result;
  const TrackingFrames prepare(camera, options.max_tracking_width);
  ReverseFrameCache cache(frames, prepare, k0, k1, options.max_cached_frames);
  const FrameSource forward_source = [&](int64_t index) -> StatusOr<cv::Mat> {
    StatusOr<cv::Mat> frame = frames(index);
    if (!frame.ok()) return frame;
    cv::Mat grey = prepare.Prepare(*frame);
    cache.Put(index, grey);
    return grey;
  };
  const FrameSource backward_source = [&](int64_t index) { return cache.Get(index); };
  int64_t forward_done = 0;
  PropagationHooks forward_hooks = hooks;
  if (hooks.progress) forward_hooks.progress = [&](int64_t n) { forward_done = n; hooks.progress(n); };
  std::unique_ptr<TrackingMemory> memory;
  if (options.reacquire) memory = std::make_unique<TrackingMemory>(camera, twin, options);
  result.forward = Propagate(forward_source, k0, k1, pose0, camera, twin, options, forward_hooks, memory.get());
  PropagationHooks backward_hooks = hooks;
  if (hooks.progress) backward_hooks.progress = [&](int64_t n) { hooks.progress(forward_done + n); };
  if (!result.forward.cancelled) {
    result.backward = Propagate(backward_source, k1, k0, pose1, camera, twin, options, backward_hooks, memory.get());
  } else {
    result.backward.cancelled = true;
  }
  if (result.forward.cancelled || result.backward.cancelled) {
    result.status = Status::Error("cancelled");
    return result;
  }
  IntervalTracks tracks;
  tracks.k0 = k0;
  tracks.k1 = k1;
  tracks.pose0 = pose0;
  tracks.pose1 = pose1;
  tracks.forward = result.forward.poses;
  tracks.backward = result.backward.poses;
  for (const PropagationResult* pass : {&result.forward, &result.backward})
    for (const LostFrame& l : pass->lost)
      if (l.reason == GapReason::kNoContent) tracks.no_content.push_back(l.index);
  result.fusion = FuseInterval(tracks, options.fusion);
  return result;
}

StatusOr<OpenEndResult> TrackOpenEnd(const FrameSource& frames, int64_t key, const Rigid3& pose, int64_t end,
                                     const CameraModel& camera, const PatientTwin& twin,
                                     const PropagationOptions& options, const PropagationHooks& hooks) {
  OpenEndResult out;
  if (end == key) return out;
  if (end > key) {
    out.track = Propagate(frames, key, end, pose, camera, twin, options, hooks);
  } else {
    const TrackingFrames prepare(camera, options.max_tracking_width);
    ReverseFrameCache cache(frames, prepare, end, key, options.max_cached_frames);
    const FrameSource backward_source = [&](int64_t index) { return cache.Get(index); };
    out.track = Propagate(backward_source, key, end, pose, camera, twin, options, hooks);
  }
  if (out.track.cancelled) return Status::Error("cancelled");
  out.poses = OpenEndPoses(out.track.poses, end > key);
  out.gaps = OpenEndGaps(out.track.poses, out.track.lost, std::min(key + 1, end), std::max(key - 1, end));
  return out;
}

}  // namespace twinlabel
