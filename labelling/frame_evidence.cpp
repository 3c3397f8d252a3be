#include "labelling/frame_evidence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

namespace twinlabel {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  return v[mid];
}

double Mad(const std::vector<double>& v, double median) {
  std::vector<double> dev(v.size());
  for (size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - median);
  return Median(dev);
}

// Collects per-frame hits of several types and turns each run of consecutive frames of one type into one flag,
// with the worst severity (and its value) of the run.
class RunCollector {
 public:
  void Hit(AnomalyType type, int64_t frame, double severity, double value) {
    auto& runs = runs_[type];
    if (!runs.empty() && runs.back().last + 1 == frame) {
      AnomalyFlag& f = runs.back();
      f.last = frame;
      if (severity > f.severity) {
        f.severity = severity;
        f.value = value;
      }
      return;
    }
    runs.push_back({type, frame, frame, severity, value});
  }
  void AppendTo(std::vector<AnomalyFlag>& out) const {
    for (const auto& [type, runs] : runs_) out.insert(out.end(), runs.begin(), runs.end());
  }

 private:
  std::map<AnomalyType, std::vector<AnomalyFlag>> runs_;
};

void SortFlags(std::vector<AnomalyFlag>& flags) {
  std::sort(flags.begin(), flags.end(), [](const AnomalyFlag& a, const AnomalyFlag& b) {
    return a.first != b.first ? a.first < b.first : a.type < b.type;
  });
}

// Severity >= 1 of a value under its threshold (lower is worse).
double Below(double threshold, double value, double floor) { return std::max(1.0, threshold / std::max(value, floor)); }

}  // namespace

StatusOr<VideoContentScan> ScanVideoContent(VideoSource& video, const FrameContentOptions& options, Job* job) {
  if (!options.Check()) return Status::Error("frame content options are inconsistent");
  const auto start = std::chrono::steady_clock::now();
  const int64_t n = video.info().frame_count;
  if (job) job->SetTotal(n);
  VideoContentScan scan;
  scan.frames.reserve(static_cast<size_t>(std::max<int64_t>(n, 0)));
  scan.difference.reserve(scan.frames.capacity());
  cv::Mat previous;
  for (int64_t i = 0; i < n; ++i) {
    if (job && job->IsCancelRequested()) return Status::Error("content check cancelled");
    auto frame = video.Frame(i);
    if (!frame.ok()) return frame.status().WithContext("content check, frame " + std::to_string(i));
    cv::Mat reduced = ReduceForFrameContent(*frame, options);
    if (reduced.data == frame->data) reduced = reduced.clone();  // small videos: the decoder may reuse its buffer
    scan.frames.push_back(MeasureFrameContent(reduced, options));
    scan.difference.push_back(previous.empty() ? 0.0 : FrameDifference(previous, reduced, options));
    previous = std::move(reduced);
    if (job) job->Advance();
  }
  scan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  scan.frames_per_second = scan.seconds > 0 ? static_cast<double>(n) / scan.seconds : 0.0;
  return scan;
}

std::vector<AnomalyFlag> DetectFrameContentAnomalies(const VideoContentScan& scan, const AnomalyOptions& o) {
  if (!o.Check()) throw std::invalid_argument("AnomalyOptions: inconsistent thresholds");
  const size_t n = scan.frames.size();
  std::vector<FrameContentClass> cls(n);
  std::vector<double> means, brights, contrasts, sharpness, differences;
  for (size_t i = 0; i < n; ++i) {
    const FrameContent& c = scan.frames[i];
    cls[i] = ClassifyFrameContent(c, o.content);
    if (cls[i] != FrameContentClass::kContent) continue;
    means.push_back(c.mean);
    brights.push_back(c.bright_fraction);
    contrasts.push_back(c.contrast);
    sharpness.push_back(c.sharpness);
    if (i > 0 && cls[i - 1] == FrameContentClass::kContent && i < scan.difference.size())
      differences.push_back(scan.difference[i]);
  }
  // The relative rules need a sequence to be relative to.
  const bool relative = means.size() >= 5;
  const double med_mean = Median(means), med_bright = Median(brights), med_contrast = Median(contrasts),
               med_sharp = Median(sharpness), med_diff = Median(differences);
  const double cut_threshold =
      std::max(o.scene_cut_min_difference, med_diff + o.scene_cut_k * 1.4826 * Mad(differences, med_diff));
  const double over_threshold = std::max(o.overexposed_fraction, med_bright + o.overexposed_margin);

  RunCollector runs;
  std::vector<bool> clean(n, false);  // content, and no single-frame content flag
  for (size_t i = 0; i < n; ++i) {
    const FrameContent& c = scan.frames[i];
    const int64_t f = static_cast<int64_t>(i);
    if (cls[i] == FrameContentClass::kBlack) {
      runs.Hit(AnomalyType::kBlackFrames, f, std::max(1.0, c.dark_fraction / o.content.black_dark_fraction),
               c.dark_fraction);
      continue;
    }
    if (cls[i] == FrameContentClass::kBlank) {
      runs.Hit(AnomalyType::kBlankFrames, f, Below(o.content.blank_contrast + 1, c.spread + 1, 1.0), c.spread);
      continue;
    }
    clean[i] = true;
    if (c.bright_fraction >= over_threshold) {
      clean[i] = false;
      runs.Hit(AnomalyType::kOverexposed, f, c.bright_fraction / over_threshold, c.bright_fraction);
    } else if (relative && c.mean < o.underexposed_ratio * med_mean) {
      clean[i] = false;
      runs.Hit(AnomalyType::kUnderexposed, f, Below(o.underexposed_ratio * med_mean, c.mean, 1e-3), c.mean);
    } else if (relative && c.contrast < o.smoke_contrast_ratio * med_contrast &&
               c.sharpness < o.smoke_sharpness_ratio * med_sharp) {
      clean[i] = false;
      runs.Hit(AnomalyType::kSmoke, f, Below(o.smoke_contrast_ratio * med_contrast, c.contrast, 1e-3), c.contrast);
    } else if (relative && c.sharpness < o.blur_sharpness_ratio * med_sharp) {
      clean[i] = false;
      runs.Hit(AnomalyType::kBlurred, f, Below(o.blur_sharpness_ratio * med_sharp, c.sharpness, 1e-3), c.sharpness);
    }
    // Repeats and cuts between two clean frames only: the step into smoke or blur is not a cut, and a hazy or blurred
    // scene changes little from frame to frame without being repeated.
    if (i == 0 || !clean[i] || !clean[i - 1] || i >= scan.difference.size()) continue;
    const double d = scan.difference[i];
    if (d <= o.duplicate_difference)
      runs.Hit(AnomalyType::kDuplicatedFrames, f, (o.duplicate_difference + 0.05) / (d + 0.05), d);
    else if (relative && d > cut_threshold)
      runs.Hit(AnomalyType::kSceneCut, f, d / cut_threshold, d);
  }
  std::vector<AnomalyFlag> out;
  runs.AppendTo(out);
  SortFlags(out);
  return out;
}

std::vector<AnomalyFlag> DetectPoseEvidenceAnomalies(const std::vector<PoseSample>& samples,
                                                     const std::vector<TrackGap>& gaps, double fps,
                                                     const AnomalyOptions& o) {
  if (!o.Check()) throw std::invalid_argument("AnomalyOptions: inconsistent thresholds");
  const double rate = fps > 0 ? fps : 25.0;
  const int64_t span_limit = std::max<int64_t>(1, std::llround(o.interpolated_span_s * rate));
  RunCollector interpolated, low;
  for (const PoseSample& s : samples) {
    if (s.is_keyframe) continue;
    if (s.is_interpolated) {
      interpolated.Hit(AnomalyType::kInterpolatedSpan, s.frame, 1.0, 0.0);
    } else if (s.is_tracked && std::isfinite(s.confidence) && s.confidence < o.low_confidence) {
      low.Hit(AnomalyType::kLowConfidence, s.frame, Below(o.low_confidence, s.confidence, 1e-3), s.confidence);
    }
  }
  std::vector<AnomalyFlag> runs, out;
  interpolated.AppendTo(runs);
  low.AppendTo(runs);
  for (AnomalyFlag& f : runs) {
    const int64_t length = f.last - f.first + 1;
    if (f.type == AnomalyType::kInterpolatedSpan) {
      if (length <= span_limit) continue;
      f.value = static_cast<double>(length);
      f.severity = static_cast<double>(length) / static_cast<double>(span_limit);
    } else if (static_cast<double>(length) < o.low_confidence_frames) {
      continue;
    }
    out.push_back(f);
  }
  for (const TrackGap& g : gaps) {
    if (g.last < g.first) continue;
    const double length = static_cast<double>(g.last - g.first + 1);
    out.push_back({AnomalyType::kTrackingGap, g.first, g.last, 1.0 + length, length});
  }
  SortFlags(out);
  return out;
}

std::string ContentCheckSettingKey(int64_t sequence_id) {
  return "check.content_frames." + std::to_string(sequence_id);
}

StatusOr<std::vector<AnomalyFlag>> DetectFrameEvidence(ProjectStore& store, const SequenceRecord& sequence,
                                                       const std::vector<PoseSample>& samples,
                                                       const std::vector<AnomalyRecord>& existing,
                                                       const AnomalyOptions& anomaly_options,
                                                       const FrameEvidenceOptions& options,
                                                       FrameEvidenceReport* report) {
  FrameEvidenceReport local;
  FrameEvidenceReport& r = report ? *report : local;
  auto gaps = store.ReadTrackGaps(sequence.id);
  if (!gaps.ok()) return gaps.status();
  std::vector<AnomalyFlag> flags = DetectPoseEvidenceAnomalies(samples, *gaps, sequence.fps, anomaly_options);
  if (options.measure_content) {
    const std::string path = store.ResolvePath(sequence.video_path);
    VideoOpenOptions vo;
    vo.grey = true;
    vo.cache_bytes = size_t(64) << 20;  // read once, in order
    auto video = VideoSource::Open(path, vo);
    if (!video.ok())
      return video.status().WithContext("content check of '" + sequence.video_path + "' (use --no-video to skip)");
    auto scan = ScanVideoContent(**video, anomaly_options.content, options.job);
    if (!scan.ok()) return scan.status();
    const std::vector<AnomalyFlag> content = DetectFrameContentAnomalies(*scan, anomaly_options);
    flags.insert(flags.end(), content.begin(), content.end());
    r.content_measured = true;
    r.content_frames = static_cast<int64_t>(scan->frames.size());
    r.content_seconds = scan->seconds;
    r.content_frames_per_second = scan->frames_per_second;
    if (Status s = store.SetSetting(ContentCheckSettingKey(sequence.id), std::to_string(r.content_frames)); !s.ok())
      return s;
  } else {
    for (const AnomalyRecord& a : existing) {
      const auto type = AnomalyTypeFromName(a.type);
      if (a.review != ReviewState::kOpen || !type || !IsFrameContentAnomaly(*type)) continue;
      flags.push_back({*type, a.first, a.last, a.severity, a.value});
      ++r.content_flags_kept;
    }
  }
  SortFlags(flags);
  return flags;
}

}  // namespace twinlabel
