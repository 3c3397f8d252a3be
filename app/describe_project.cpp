#include <filesystem>

#include "app/describe.h"
#include "labelling/keyframe_timing.h"
#include "labelling/project_setup.h"
#include "labelling/project_summary.h"
#include "labelling/sequence_stereo.h"

namespace twinlabel::app {
namespace {

// The stereo view of a sequence as `info` shows it: the stored record (paths relative to the project, as `new
// --json` prints them), the files it resolves to and the stereo calibration's baseline. Unusable stored files do not
// fail `info`: the record is shown with the reason.
nlohmann::json StereoToJson(const ProjectStore& store, const SequenceRecord& sequence,
                            const SequenceStereoRecord& record) {
  nlohmann::json j = {{"layout", record.layout},
                      {"right_video_path", record.right_video_path},
                      {"calibration_path", record.calibration_path}};
  StatusOr<std::optional<SequenceStereo>> loaded = LoadSequenceStereo(store, sequence);
  if (!loaded.ok() || !loaded->has_value()) {
    j["error"] = loaded.ok() ? "the stereo record could not be read" : loaded.status().message();
    return j;
  }
  const SequenceStereo& st = **loaded;
  j["right_video"] = st.right_video;
  j["calibration"] = st.calibration;
  j["baseline_mm"] = st.stereo.right_from_left->translation.norm();
  j["right_camera"] = {{"width", st.stereo.right->width}, {"height", st.stereo.right->height}};
  std::error_code ec;
  if (!std::filesystem::exists(st.right_video, ec)) j["error"] = "the right video is missing: " + st.right_video;
  return j;
}

}  // namespace

StatusOr<nlohmann::json> DescribeProject(const std::string& path) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(path, OpenMode::kReadOnly);
  if (!store.ok()) return store.status();
  StatusOr<nlohmann::json> doc = DescribeProjectJson(**store);
  if (!doc.ok()) return doc.status();
  StatusOr<std::vector<SequenceRecord>> sequences = (*store)->ListSequences();
  if (!sequences.ok()) return sequences.status();
  for (nlohmann::json& j : (*doc)["sequences"]) {
    const int64_t id = j.value("id", int64_t{-1});
    for (const SequenceRecord& s : *sequences) {
      if (s.id != id) continue;
      StatusOr<std::optional<SequenceStereoRecord>> record = (*store)->GetSequenceStereo(id);
      if (!record.ok()) return record.status();
      if (record->has_value()) j["stereo"] = StereoToJson(**store, s, **record);
      StatusOr<std::string> mark = SequenceCalibrationMark(**store, id);
      if (!mark.ok()) return mark.status();
      j["intrinsics_estimated"] = !mark->empty();
      j["intrinsics_source"] = mark->empty() ? std::string("calibration") : *mark;
    }
  }
  // Expert seconds per keyframe (median, p90) per author, manual and proposed, when the audit log can tell.
  StatusOr<std::vector<AuditEntry>> audit = (*store)->ReadAudit();
  if (!audit.ok()) return audit.status();
  const KeyframeTiming timing = ComputeKeyframeTiming(*audit);
  if (!timing.empty()) (*doc)["keyframe_seconds"] = KeyframeTimingJson(timing);
  (*doc)["path"] = path;
  return doc;
}

}  // namespace twinlabel::app
