#include "labelling/relink.h"

#include <cmath>
#include <filesystem>

#include "assets/twin_io.h"
#include "assets/video_source.h"
#include "labelling/calibration_command.h"
#include "labelling/project_setup.h"
#include "labelling/sequence_context.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).lexically_normal().string() : p.string();
}

// A refusal that --force would let through: an error without it, a warning with it.
Status Difference(bool force, const std::string& what, std::vector<std::string>* warnings) {
  if (!force) return Status::Error(what + "; pass --force to relink anyway");
  warnings->push_back(what + " (relinked with --force)");
  return Status::Ok();
}

Status CheckVideo(const ProjectStore& store, const SequenceRecord& seq, bool force, RelinkPlan* plan) {
  std::error_code ec;
  if (!fs::is_regular_file(plan->after, ec) && !fs::is_directory(plan->after, ec))
    return Status::Error("video " + plan->after + " is neither a file nor an image folder");
  auto sequences = store.ListSequences();
  if (!sequences.ok()) return sequences.status();
  for (const SequenceRecord& other : *sequences)
    if (other.id != seq.id && Canonical(store.ResolvePath(other.video_path)) == Canonical(plan->after))
      return Status::Error("video " + plan->after + " is already the video of sequence '" + other.name + "'");
  auto video = VideoSource::Open(plan->after);
  if (!video.ok()) return video.status().WithContext("cannot relink to " + plan->after);
  const VideoInfo& info = (*video)->info();
  if (info.width != seq.width || info.height != seq.height)
    return Status::Error("video " + plan->after + " is " + Size(info.width, info.height) + " but sequence '" +
                         seq.name + "' is " + Size(seq.width, seq.height) +
                         " (its calibration and labels are for that size): not the same recording");
  if (seq.frame_count > 0 && info.frame_count != seq.frame_count)
    return Difference(force, "video " + plan->after + " has " + std::to_string(info.frame_count) +
                                 " frames but sequence '" + seq.name + "' has " + std::to_string(seq.frame_count) +
                                 " (another cut of the recording would shift every label)",
                      &plan->warnings);
  return Status::Ok();
}

Status CheckCalibration(const SequenceRecord& seq, bool force, RelinkPlan* plan) {
  auto loaded = LoadCameraForVideo(plan->after, seq.width, seq.height);
  if (!loaded.ok()) return loaded.status().WithContext("cannot relink to calibration " + plan->after);
  plan->camera = loaded->camera;
  for (const std::string& w : loaded->warnings) plan->warnings.push_back(w);
  const CameraModel stored = SequenceCamera(seq);
  const Eigen::Matrix3d a = stored.K(), b = plan->camera.K();
  bool same = (a - b).cwiseAbs().maxCoeff() <= 1e-6 * std::max(1.0, a.cwiseAbs().maxCoeff());
  const std::vector<double> da = stored.Distortion(), db = plan->camera.Distortion();
  const size_t n = std::max(da.size(), db.size());
  for (size_t i = 0; i < n && same; ++i)
    same = std::abs((i < da.size() ? da[i] : 0.0) - (i < db.size() ? db[i] : 0.0)) <= 1e-9;
  if (!same)
    return Difference(force, "calibration " + plan->after + " has other intrinsics than sequence '" + seq.name +
                                 "' stored (fx " + std::to_string(a(0, 0)) + " -> " + std::to_string(b(0, 0)) +
                                 "); to change the calibration use `twinlabel calib set`",
                      &plan->warnings);
  return Status::Ok();
}

Status CheckTwin(const ProjectStore& store, const SequenceRecord& seq, bool force, RelinkPlan* plan) {
  if (seq.twin_id == 0) return Status::Error("sequence '" + seq.name + "' has no twin to relink");
  auto record = store.GetTwin(seq.twin_id);
  if (!record.ok()) return record.status();
  plan->before = record->description_path;
  TwinLoadOptions options;
  options.allow_outside_paths = TwinAllowsOutsidePaths(store, record->id);
  auto twin = LoadTwin(plan->after, options);
  if (!twin.ok()) return twin.status().WithContext("cannot relink to twin " + plan->after);
  std::string stored_names, new_names;
  for (const TwinStructureRecord& s : record->structures) stored_names += (stored_names.empty() ? "" : ", ") + s.name;
  for (const TwinStructure& s : twin->structures) new_names += (new_names.empty() ? "" : ", ") + s.name;
  if (!record->structures.empty() && stored_names != new_names)
    if (Status s = Difference(force, "twin " + plan->after + " has structures [" + new_names + "] but twin '" +
                                         record->name + "' stored [" + stored_names + "]",
                              &plan->warnings);
        !s.ok())
      return s;
  auto sequences = store.ListSequences();
  if (!sequences.ok()) return sequences.status();
  for (const SequenceRecord& other : *sequences)
    if (other.id != seq.id && other.twin_id == seq.twin_id)
      plan->warnings.push_back("sequence '" + other.name + "' shares twin '" + record->name + "' and follows the relink");
  return Status::Ok();
}

}  // namespace

const char* RelinkTargetName(RelinkTarget target) {
  switch (target) {
    case RelinkTarget::kVideo: return "video";
    case RelinkTarget::kCalibration: return "calibration";
    case RelinkTarget::kTwin: return "twin";
  }
  return "?";
}

StatusOr<RelinkPlan> PrepareRelink(const ProjectStore& store, const SequenceRecord& sequence, RelinkTarget target,
                                   const std::string& path, bool force) {
  RelinkPlan plan;
  plan.sequence = sequence;
  plan.target = target;
  if (path.empty()) return Status::Error(std::string("relink needs the new ") + RelinkTargetName(target) + " file");
  plan.after = fs::absolute(path).lexically_normal().string();
  std::error_code ec;
  if (!fs::exists(plan.after, ec))
    return Status::Error(std::string("the new ") + RelinkTargetName(target) + " " + plan.after + " does not exist");
  Status checked = Status::Ok();
  switch (target) {
    case RelinkTarget::kVideo:
      plan.before = sequence.video_path;
      checked = CheckVideo(store, sequence, force, &plan);
      break;
    case RelinkTarget::kCalibration:
      plan.before = sequence.calibration_path;
      checked = CheckCalibration(sequence, force, &plan);
      break;
    case RelinkTarget::kTwin: checked = CheckTwin(store, sequence, force, &plan); break;
  }
  if (!checked.ok()) return checked.WithContext("relink " + std::string(RelinkTargetName(target)) + " of sequence '" +
                                                sequence.name + "'");
  return plan;
}

RelinkCommand::RelinkCommand(RelinkPlan plan) : plan_(std::move(plan)) {
  if (plan_.target == RelinkTarget::kCalibration)
    calibration_ = std::make_unique<CalibrationCommand>(plan_.sequence.id, plan_.after, plan_.camera);
}

std::string RelinkCommand::Label() const { return std::string("Relink ") + RelinkTargetName(plan_.target); }

Status RelinkCommand::Apply(ProjectStore& store) {
  if (calibration_) return calibration_->Apply(store);
  if (!captured_) {
    // The path as stored now (it may have changed since the plan was made).
    if (plan_.target == RelinkTarget::kVideo) {
      auto seq = store.GetSequence(plan_.sequence.id);
      if (!seq.ok()) return seq.status();
      before_absolute_ = store.ResolvePath(seq->video_path);
    } else {
      auto twin = store.GetTwin(plan_.sequence.twin_id);
      if (!twin.ok()) return twin.status();
      before_absolute_ = store.ResolvePath(twin->description_path);
    }
  }
  Status s = plan_.target == RelinkTarget::kVideo ? store.SetSequenceVideo(plan_.sequence.id, plan_.after)
                                                  : store.SetTwinDescription(plan_.sequence.twin_id, plan_.after);
  if (s.ok()) captured_ = true;
  return s;
}

Status RelinkCommand::Revert(ProjectStore& store) {
  if (calibration_) return calibration_->Revert(store);
  if (!captured_) return Status::Error("the relink was never applied");
  return plan_.target == RelinkTarget::kVideo ? store.SetSequenceVideo(plan_.sequence.id, before_absolute_)
                                              : store.SetTwinDescription(plan_.sequence.twin_id, before_absolute_);
}

StatusOr<RelinkPlan> RelinkSequence(ProjectStore& store, UndoStack& history, int64_t sequence_id, RelinkTarget target,
                                    const std::string& path, bool force) {
  auto sequence = store.GetSequence(sequence_id);
  if (!sequence.ok()) return sequence.status();
  auto plan = PrepareRelink(store, *sequence, target, path, force);
  if (!plan.ok()) return plan.status();
  if (Status s = history.Apply(std::make_unique<RelinkCommand>(*plan)); !s.ok())
    return s.WithContext("cannot store the relink");
  return plan;
}

}  // namespace twinlabel
