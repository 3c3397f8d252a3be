#include "labelling/export_csv.h"
#include "labelling/project_setup.h"

#include <filesystem>
#include <set>

#include "assets/pose_track.h"
#include "labelling/export_util.h"
#include "labelling/pose_exchange.h"
#include "labelling/sequence_context.h"

namespace twinlabel {

namespace fs = std::filesystem;
using export_util::Num;

StatusOr<DatasetExportResult> ExportCsv(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const DatasetExportOptions& options, Job& job) {
  DatasetExportResult result;
  const fs::path out(options.out_dir);
  if (Status s = export_util::MakeDirs(out.string()); !s.ok()) return s;
  std::string csv =
      "sequence,patient_id,frame,source,keyframe,phase,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz,inliers,"
      "inlier_ratio,reprojection_px,visible_fraction,confidence\n";
  auto opt = [](double v) { return std::isfinite(v) ? Num(v) : std::string(); };
  job.SetTotal(static_cast<int64_t>(sequences.size()));
  std::vector<std::pair<std::string, int64_t>> names;
  for (const SequenceRecord& seq : sequences) names.emplace_back(seq.name, seq.id);
  auto stems = export_util::SequenceFileNames(names, "");  // never two sequences in one JSON, never outside `out`
  if (!stems.ok()) return stems.status();
  for (size_t si = 0; si < sequences.size(); ++si) {
    const SequenceRecord& seq = sequences[si];
    auto sel = SelectExportFrames(store, seq, options.filter);
    if (!sel.ok()) return sel.status();
    result.frames_excluded_flagged += sel->excluded_flagged;
    result.frames_excluded_review += sel->excluded_review;
    result.exclusions.push_back(sel->exclusions);
    PoseTrack track;
    track.camera = SequenceCamera(seq);
    track.fps = seq.fps;
    track.extra["intrinsics"] = IntrinsicsSources(store, {seq})[seq.name];  // "calibration" or "estimated:fov=.."
    for (const ExportFrame& f : sel->frames) {
      const PoseQuality& q = f.quality;
      csv += seq.name + "," + seq.patient_id + "," + std::to_string(f.frame) + "," + PoseSourceName(f.source) + "," +
             (f.is_keyframe ? "1" : "0") + "," + SurgicalPhaseName(f.phase) + "," +
             export_util::PoseValues(f.cam_from_twin, ",") + "," + (q.inliers >= 0 ? std::to_string(q.inliers) : "") +
             "," + opt(q.inlier_ratio) + "," + opt(q.reprojection_px) + "," + opt(q.visible_fraction) + "," +
             opt(q.confidence) + "\n";
      PoseTrackFrame pf;
      pf.index = f.frame;
      pf.cam_from_twin = f.cam_from_twin;
      pf.extra["source"] = PoseSourceName(f.source);
      track.frames.push_back(pf);
      ++result.frames_written;
    }
    // The observed contours of the exported frames (raw video pixels, as the poses' camera sees them).
    auto contours = ObservedContoursJson(store, seq.id);
    if (!contours.ok()) return contours.status();
    std::set<int64_t> exported;
    for (const PoseTrackFrame& pf : track.frames) exported.insert(pf.index);
    nlohmann::json kept = nlohmann::json::array();
    for (const nlohmann::json& c : *contours)
      if (exported.count(c.at("frame").get<int64_t>())) kept.push_back(c);
    if (!kept.empty()) track.extra["observed_contours"] = std::move(kept);
    const std::string json_path = (out / ((*stems)[si] + ".pose_track.json")).string();
    if (Status s = WritePoseTrack(json_path, track); !s.ok()) return s;
    job.Advance();
  }
  if (Status s = export_util::WriteTextAtomic((out / "poses.csv").string(), csv); !s.ok()) return s;
  result.manifest_path = (out / "poses.csv").string();
  return result;
}

}  // namespace twinlabel
