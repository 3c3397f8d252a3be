#include "labelling/pose_exchange.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "labelling/record_json.h"

namespace twinlabel {
namespace {

StatusOr<CameraModel> SequenceCamera(const SequenceRecord& s) {
  if (!(s.fx > 0 && s.fy > 0) || s.width <= 0 || s.height <= 0)
    return Status::Error("sequence '" + s.name + "' has no camera intrinsics or image size (add it again with a "
                         "calibration)");
  Eigen::Matrix3d K;
  K << s.fx, 0, s.cx, 0, s.fy, s.cy, 0, 0, 1;
  return CameraModel::FromK(K, s.width, s.height, s.dist);
}

bool ParseInt(const std::string& text, int64_t* out) {
  if (text.empty()) return false;
  size_t used = 0;
  try {
    *out = std::stoll(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size();
}

}  // namespace

const char* FrameStateName(const FramePose& pose) {
  switch (pose.source) {
    case PoseSource::kTrackedForward:
    case PoseSource::kTrackedBackward:
    case PoseSource::kFused: return pose.quality.reacquired ? "reacquired" : "tracked";
    case PoseSource::kInterpolated: return "interpolated";
    case PoseSource::kRegisteredIcp:
    case PoseSource::kRegisteredLearned: return "registered";
    case PoseSource::kImported: return "imported";
    case PoseSource::kManual: return "keyframe";
  }
  return "tracked";
}

std::optional<PoseSelection> PoseSelectionFromName(const std::string& name) {
  if (name == "all") return PoseSelection::kAll;
  if (name == "keyframes") return PoseSelection::kKeyframes;
  if (name == "tracked") return PoseSelection::kTracked;
  return std::nullopt;
}

StatusOr<nlohmann::json> ObservedContoursJson(const ProjectStore& store, int64_t sequence_id) {
  StatusOr<std::vector<ObservedContour>> contours = store.ListObservedContours(sequence_id);
  if (!contours.ok()) return contours.status();
  nlohmann::json list = nlohmann::json::array();
  for (const ObservedContour& c : *contours) {
    nlohmann::json j = ObservedContourToJson(c);
    j.erase("sequence_id");
    list.push_back(std::move(j));
  }
  return list;
}

StatusOr<PoseTrack> ExportPoseTrack(const ProjectStore& store, const SequenceRecord& sequence,
                                    PoseSelection selection) {
  StatusOr<CameraModel> camera = SequenceCamera(sequence);
  if (!camera.ok()) return camera.status();
  std::map<int64_t, PoseTrackFrame> frames;
  if (selection != PoseSelection::kKeyframes) {
    StatusOr<std::vector<FramePose>> poses = store.ReadFramePoses(sequence.id);
    if (!poses.ok()) return poses.status();
    for (const FramePose& p : *poses) {
      PoseTrackFrame& f = frames[p.frame];
      f.index = p.frame;
      f.cam_from_twin = p.cam_from_twin;
      f.extra = {{"source", PoseSourceName(p.source)},
                 {"quality", QualityToJson(p.quality)},
                 {"state", FrameStateName(p)}};
    }
  }
  if (selection != PoseSelection::kTracked) {
    StatusOr<std::vector<KeyframeRecord>> keys = store.ListKeyframes(sequence.id);
    if (!keys.ok()) return keys.status();
    for (const KeyframeRecord& k : *keys) {
      PoseTrackFrame& f = frames[k.frame];  // a keyframe wins over a computed pose of the same frame
      f.index = k.frame;
      f.cam_from_twin = k.cam_from_twin;
      f.extra = {{"source", PoseSourceName(k.source)}, {"quality", nlohmann::json::object()},
                 {"keyframe", true},                   {"author", k.author},
                 {"state", "keyframe"}};
      if (!k.note.empty()) f.extra["note"] = k.note;
      if (k.phase != SurgicalPhase::kNone) f.extra["phase"] = SurgicalPhaseName(k.phase);
    }
  }
  PoseTrack track;
  track.camera = *camera;
  track.fps = sequence.fps;
  if (selection != PoseSelection::kKeyframes) {
    // The frames tracking gave no pose, so that a reader can tell a loss from a frame never tracked.
    StatusOr<std::vector<TrackGap>> gaps = store.ReadTrackGaps(sequence.id);
    if (!gaps.ok()) return gaps.status();
    nlohmann::json list = nlohmann::json::array();
    for (const TrackGap& g : *gaps) list.push_back({{"first", g.first}, {"last", g.last}, {"reason", g.reason}});
    track.extra["gaps"] = std::move(list);
  }
  // The experts' observed contours (raw video pixels), listed whole: a frame may have contours and no pose.
  StatusOr<nlohmann::json> contours = ObservedContoursJson(store, sequence.id);
  if (!contours.ok()) return contours.status();
  if (!contours->empty()) track.extra["observed_contours"] = std::move(*contours);
  track.frames.reserve(frames.size());
  for (auto& [index, frame] : frames) track.frames.push_back(std::move(frame));
  return track;
}

StatusOr<KeyframeImportResult> ImportKeyframesFromTrack(ProjectStore& store, const SequenceRecord& sequence,
                                                        const PoseTrack& track, const KeyframeImportOptions& options,
                                                        const std::string& origin) {
  if (!options.Check()) return Status::Error("invalid keyframe import options");
  KeyframeImportResult result;
  std::map<int64_t, const PoseTrackFrame*> by_index;
  for (const PoseTrackFrame& f : track.frames) by_index[f.index] = &f;
  std::vector<const PoseTrackFrame*> chosen;
  if (options.frames.empty()) {
    for (const auto& [index, f] : by_index) chosen.push_back(f);
  } else {
    std::string missing;
    for (int64_t index : options.frames) {
      auto it = by_index.find(index);
      if (it == by_index.end()) missing += (missing.empty() ? "" : ", ") + std::to_string(index);
      else chosen.push_back(it->second);
    }
    if (!missing.empty()) return Status::Error("the pose track has no pose for frame(s) " + missing);
  }
  if (chosen.empty()) return Status::Error("the pose track has no frames to import");
  if (sequence.width > 0 && (track.camera.width != sequence.width || track.camera.height != sequence.height)) {
    result.warnings.push_back("the pose track's image size " + std::to_string(track.camera.width) + "x" +
                              std::to_string(track.camera.height) + " differs from the sequence's " +
                              std::to_string(sequence.width) + "x" + std::to_string(sequence.height));
  } else if (sequence.fx > 0) {
    const double rel = std::max(std::abs(track.camera.fx - sequence.fx) / sequence.fx,
                                std::abs(track.camera.fy - sequence.fy) / sequence.fy);
    if (rel > options.focal_tolerance) {
      std::ostringstream msg;
      msg << "the pose track's focal length (" << track.camera.fx << ", " << track.camera.fy
          << " px) differs from the sequence calibration's (" << sequence.fx << ", " << sequence.fy << " px)";
      result.warnings.push_back(msg.str());
    }
  }
  std::vector<KeyframeRecord> keys;
  keys.reserve(chosen.size());
  for (const PoseTrackFrame* f : chosen) {
    KeyframeRecord k;
    k.sequence_id = sequence.id;
    k.frame = f->index;
    k.cam_from_twin = f->cam_from_twin;
    k.source = options.source;
    if (f->extra.contains("note") && f->extra["note"].is_string()) k.note = f->extra["note"].get<std::string>();
    if (f->extra.contains("phase") && f->extra["phase"].is_string())
      k.phase = SurgicalPhaseFromName(f->extra["phase"].get<std::string>()).value_or(SurgicalPhase::kNone);
    keys.push_back(std::move(k));
  }
  StatusOr<int64_t> replaced = store.ImportKeyframes(sequence.id, keys, origin);
  if (!replaced.ok()) return replaced.status();
  result.imported = static_cast<int64_t>(keys.size());
  result.replaced = *replaced;
  return result;
}

StatusOr<std::vector<int64_t>> ParseFrameList(const std::string& text) {
  std::set<int64_t> frames;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(std::remove_if(item.begin(), item.end(), [](unsigned char c) { return std::isspace(c); }), item.end());
    if (item.empty()) continue;
    const std::string bad = "bad frame list item '" + item + "' (use e.g. 0,300,600 or 0-900:300)";
    const size_t dash = item.find('-', 1);
    if (dash == std::string::npos) {
      int64_t f = 0;
      if (!ParseInt(item, &f) || f < 0) return Status::Error(bad);
      frames.insert(f);
      continue;
    }
    std::string last_text = item.substr(dash + 1);
    int64_t step = 1;
    if (const size_t colon = last_text.find(':'); colon != std::string::npos) {
      if (!ParseInt(last_text.substr(colon + 1), &step) || step <= 0) return Status::Error(bad);
      last_text = last_text.substr(0, colon);
    }
    int64_t first = 0, last = 0;
    if (!ParseInt(item.substr(0, dash), &first) || !ParseInt(last_text, &last) || first < 0 || last < first)
      return Status::Error(bad);
    if ((last - first) / step > 10'000'000) return Status::Error(bad + ": range too long");
    for (int64_t f = first; f <= last; f += step) frames.insert(f);
  }
  if (frames.empty()) return Status::Error("empty frame list '" + text + "'");
  return std::vector<int64_t>(frames.begin(), frames.end());
}

}  // namespace twinlabel
