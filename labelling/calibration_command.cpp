#include "labelling/calibration_command.h"

#include <algorithm>
#include <cmath>

#include "labelling/project_setup.h"
#include "labelling/sequence_context.h"

namespace twinlabel {

std::vector<OverlayMotion> MeasureOverlayMotion(const PatientTwin& twin, const std::vector<KeyframeRecord>& keyframes,
                                                const CameraModel& before, const CameraModel& after,
                                                size_t max_points) {
  std::vector<Eigen::Vector3d> points;
  size_t total = 0;
  for (const TwinStructure& s : twin.structures) total += s.mesh.positions.size();
  const size_t stride = std::max<size_t>(1, max_points > 0 ? (total + max_points - 1) / max_points : 1);
  size_t k = 0;
  for (const TwinStructure& s : twin.structures)
    for (const auto& p : s.mesh.positions)
      if (k++ % stride == 0) points.push_back(p.cast<double>());
  std::vector<OverlayMotion> out;
  for (const KeyframeRecord& kf : keyframes) {
    OverlayMotion m;
    m.frame = kf.frame;
    double sum = 0.0;
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d p_in_cam = kf.cam_from_twin * p;
      const Eigen::Vector2d a = before.Project(p_in_cam);
      const Eigen::Vector2d b = after.Project(p_in_cam);
      if (!a.allFinite() || !b.allFinite()) continue;
      const double d = (a - b).norm();
      sum += d;
      m.max_px = std::max(m.max_px, d);
      ++m.points;
    }
    if (m.points > 0) m.mean_px = sum / static_cast<double>(m.points);
    out.push_back(m);
  }
  return out;
}

CalibrationCommand::CalibrationCommand(int64_t sequence_id, std::string calibration_path, CameraModel camera,
                                       std::string mark)
    : sequence_id_(sequence_id), after_{std::move(calibration_path), std::move(camera), std::move(mark)} {}

Status CalibrationCommand::Write(ProjectStore& store, int64_t sequence_id, const State& state) {
  if (state.camera.width <= 0) return Status::Error("the calibration command has no camera");
  return store.RunInTransaction([&]() -> Status {
    StatusOr<SequenceRecord> seq = store.GetSequence(sequence_id);
    if (!seq.ok()) return seq.status();
    if (state.camera.width != seq->width || state.camera.height != seq->height)
      return Status::Error("the camera is " + std::to_string(state.camera.width) + "x" +
                           std::to_string(state.camera.height) + " but sequence '" + seq->name + "' is " +
                           std::to_string(seq->width) + "x" + std::to_string(seq->height));
    if (Status s = store.SetSequenceCalibration(sequence_id, state.calibration_path, state.camera.fx, state.camera.fy,
                                                state.camera.cx, state.camera.cy, state.camera.Distortion());
        !s.ok())
      return s;
    StatusOr<std::string> mark = SequenceCalibrationMark(store, sequence_id);
    if (!mark.ok()) return mark.status();
    if (*mark != state.mark) return store.SetSetting(CalibrationSettingKey(sequence_id), state.mark);
    return Status::Ok();
  });
}

Status CalibrationCommand::Apply(ProjectStore& store) {
  if (!captured_) {
    StatusOr<SequenceRecord> seq = store.GetSequence(sequence_id_);
    if (!seq.ok()) return seq.status();
    StatusOr<std::string> mark = SequenceCalibrationMark(store, sequence_id_);
    if (!mark.ok()) return mark.status();
    before_.calibration_path = seq->calibration_path.empty() ? std::string() : store.ResolvePath(seq->calibration_path);
    before_.camera = SequenceCamera(*seq);
    before_.mark = *mark;
  }
  Status s = Write(store, sequence_id_, after_);
  if (s.ok()) captured_ = true;
  return s;
}

Status CalibrationCommand::Revert(ProjectStore& store) {
  if (!captured_) return Status::Error("the calibration change was never applied");
  return Write(store, sequence_id_, before_);
}

StatusOr<CalibrationChange> PrepareCalibrationChange(const ProjectStore& store, const SequenceRecord& sequence,
                                                     const std::string& calibration_path) {
  CalibrationChange change;
  change.sequence = sequence;
  change.before = SequenceCamera(sequence);
  StatusOr<std::string> mark = SequenceCalibrationMark(store, sequence.id);
  if (!mark.ok()) return mark.status();
  change.mark_before = *mark;
  StatusOr<VideoCamera> loaded = LoadCameraForVideo(calibration_path, sequence.width, sequence.height);
  if (!loaded.ok())
    return loaded.status().WithContext("cannot use calibration " + calibration_path + " for sequence '" +
                                       sequence.name + "'");
  change.after = loaded->camera;
  change.warnings = loaded->warnings;
  StatusOr<std::vector<KeyframeRecord>> keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  if (keyframes->empty()) return change;
  StatusOr<SequenceContext> ctx = LoadSequenceContext(store, sequence, /*open_video=*/false);
  if (!ctx.ok()) {
    change.warnings.push_back("overlay motion not measured: " + ctx.status().message());
    return change;
  }
  change.keyframes = MeasureOverlayMotion(ctx->twin, *keyframes, change.before, change.after);
  return change;
}

}  // namespace twinlabel
