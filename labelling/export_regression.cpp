#include "labelling/export_regression.h"
#include "labelling/project_setup.h"

#include <deque>
#include <filesystem>
#include <map>
#include <future>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "assets/bop_format.h"
#include "assets/image_standardisation.h"
#include "assets/mesh_io.h"
#include "core/thread_pool.h"
#include "labelling/export_resume.h"
#include "labelling/export_util.h"
#include "labelling/sequence_context.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using export_util::Num;
using export_util::PoseValues;

struct Row {
  std::string image;  // relative to the export folder
  std::string patient;
  std::string sequence;
  int64_t frame = 0;
  std::string source;
  PoseQuality quality;
  Rigid3 cam_from_prototype;
  Rigid3 cam_from_twin;
  nlohmann::json observed_contours;  // in the exported image's pixels; null when the frame has none
};

// The frame's observed contours with their points mapped into the standardised image (as the frame's pixels are).
nlohmann::json ContoursInImage(const std::vector<ObservedContour>& contours, const FrameStandardiser& st) {
  nlohmann::json list = nlohmann::json::array();
  for (const ObservedContour& c : contours) {
    nlohmann::json points = nlohmann::json::array();
    for (const Eigen::Vector2d& p : c.points_px) {
      const Eigen::Vector2d q = st.MapPixel(p);
      points.push_back({q.x(), q.y()});
    }
    list.push_back({{"structure", c.structure}, {"closed", c.closed}, {"author", c.author}, {"points", points}});
  }
  return list;
}

std::string QualityCsv(const PoseQuality& q) {
  auto opt = [](double v) { return std::isfinite(v) ? Num(v) : std::string(); };
  return (q.inliers >= 0 ? std::to_string(q.inliers) : std::string()) + "," + opt(q.inlier_ratio) + "," +
         opt(q.reprojection_px) + "," + opt(q.visible_fraction) + "," + opt(q.confidence);
}

nlohmann::json QualityJson(const PoseQuality& q) {
  nlohmann::json j = nlohmann::json::object();
  if (q.inliers >= 0) j["inliers"] = q.inliers;
  if (std::isfinite(q.inlier_ratio)) j["inlier_ratio"] = q.inlier_ratio;
  if (std::isfinite(q.reprojection_px)) j["reprojection_px"] = q.reprojection_px;
  if (std::isfinite(q.visible_fraction)) j["visible_fraction"] = q.visible_fraction;
  if (std::isfinite(q.confidence)) j["confidence"] = q.confidence;
  return j;
}

nlohmann::json PoseJson(const Rigid3& p) {
  const auto r = p.RotationRowMajor();
  return {{"R", std::vector<double>(r.begin(), r.end())},
          {"t", {p.translation.x(), p.translation.y(), p.translation.z()}}};
}

// K_default: the project setting "export.K_default" (9 numbers, row-major), else derived from the first sequence.
StatusOr<Eigen::Matrix3d> ResolveKDefault(const ProjectStore& store, const SequenceRecord& first, int size) {
  auto setting = store.GetSetting("export.K_default");
  if (!setting.ok()) return setting.status();
  if (!*setting) return DefaultStandardIntrinsics(SequenceCamera(first), size);
  std::stringstream ss(**setting);
  Eigen::Matrix3d K;
  for (int i = 0; i < 9; ++i) {
    if (!(ss >> K(i / 3, i % 3))) return Status::Error("setting export.K_default must hold 9 numbers (row-major K)");
    if (ss.peek() == ',') ss.ignore();
  }
  return K;
}

// The mesh for a mesh loss, in the prototype frame: setting "prototype.path" when set, else the first twin's
// parenchyma mapped by its prototype_from_twin (identity when the twin is not registered).
StatusOr<TriangleMesh> PrototypeMesh(const ProjectStore& store, const SequenceContext& first) {
  auto setting = store.GetSetting("prototype.path");
  if (!setting.ok()) return setting.status();
  if (*setting) return LoadMesh(store.ResolvePath(**setting));
  const int idx = first.twin.FindRole(StructureRole::kParenchyma);
  TriangleMesh mesh = first.twin.structures.at(idx >= 0 ? idx : 0).mesh;
  const Rigid3 prototype_from_twin = first.twin.prototype_from_twin.value_or(Rigid3::Identity());
  for (auto& p : mesh.positions) p = (prototype_from_twin * p.cast<double>()).cast<float>();
  mesh.normals.clear();
  mesh.ComputeVertexNormals();
  return mesh;
}

using export_util::SafeName;

}  // namespace

StatusOr<DatasetExportResult> ExportRegression(const ProjectStore& store,
                                               const std::vector<SequenceRecord>& sequences,
                                               const DatasetExportOptions& options, Job& job) {
  DatasetExportResult result;
  const fs::path out(options.out_dir);
  if (Status s = export_util::MakeDirs((out / "images").string()); !s.ok()) return s;
  auto K_default = options.K_default ? StatusOr<Eigen::Matrix3d>(*options.K_default)
                                     : ResolveKDefault(store, sequences.front(), options.size);
  if (!K_default.ok()) return K_default.status();

  auto loaded = LoadExportInputs(store, sequences, options.filter, &result);
  if (!loaded.ok()) return loaded.status();
  std::vector<SequenceContext>& contexts = loaded->contexts;
  const std::vector<ExportSelection>& selections = loaded->selections;
  const int64_t total = loaded->total_frames;
  job.SetTotal(total);

  // One image folder per sequence: names that map to one folder (e.g. "a b" and "a_b", or "Seq" and "seq" on a
  // case-insensitive disk) get the sequence id appended, so two sequences never share images.
  std::vector<std::pair<std::string, int64_t>> names;
  for (const SequenceContext& ctx : contexts) names.emplace_back(ctx.sequence.name, ctx.sequence.id);
  auto folders = export_util::SequenceFileNames(names, "images/");
  if (!folders.ok()) return folders.status();
  ExportSignature signature;
  signature.global = {{"format", "regression"},
                      {"size", options.size},
                      {"image_ext", options.image_ext},
                      {"K_default", std::vector<double>{(*K_default)(0, 0), (*K_default)(0, 1), (*K_default)(0, 2),
                                                        (*K_default)(1, 0), (*K_default)(1, 1), (*K_default)(1, 2),
                                                        (*K_default)(2, 0), (*K_default)(2, 1), (*K_default)(2, 2)}}};
  for (size_t si = 0; si < contexts.size(); ++si)
    signature.folders[(*folders)[si]] = {{"sequence_id", contexts[si].sequence.id},
                                         {"camera", CameraSignature(contexts[si].camera)}};
  if (Status s = CheckAndRecordExportSignature(out.string(), signature); !s.ok()) return s;

  const std::vector<int> params = options.image_ext == ".jpg"
                                      ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality}
                                      : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 3};
  ThreadPool pool(options.threads);
  std::vector<Row> rows;
  for (size_t si = 0; si < contexts.size(); ++si) {
    SequenceContext& ctx = contexts[si];
    StandardisationOptions sopt;
    sopt.K_default = *K_default;
    sopt.size = options.size;
    auto standardiser = FrameStandardiser::Create(ctx.camera, sopt);
    if (!standardiser.ok()) return standardiser.status().WithContext("sequence " + ctx.sequence.name);
    const Rigid3 twin_from_prototype = ctx.twin.prototype_from_twin.value_or(Rigid3::Identity()).Inverse();
    auto contours = store.ListObservedContours(ctx.sequence.id);
    if (!contours.ok()) return contours.status();
    std::map<int64_t, std::vector<ObservedContour>> contours_by_frame;
    for (ObservedContour& c : *contours) contours_by_frame[c.frame].push_back(std::move(c));
    const std::string& seq_dir = (*folders)[si];
    if (Status s = export_util::MakeDirs((out / seq_dir).string()); !s.ok()) return s;

    // Decode in order on this thread; standardise and encode on the pool, a bounded number in flight.
    std::deque<std::future<Status>> in_flight;
    // Queued tasks use `standardiser`: an early return (a failed write, a bad frame) waits for them first.
    const export_util::WaitOnExit<Status> wait_in_flight(in_flight);
    auto drain_one = [&]() -> Status {
      Status s = in_flight.front().get();
      in_flight.pop_front();
      job.Advance();
      return s;
    };
    for (const ExportFrame& f : selections[si].frames) {
      if (job.IsCancelRequested()) break;
      Row row;
      row.image = seq_dir + "/" + BopId(static_cast<int>(f.frame)) + options.image_ext;
      row.patient = ctx.sequence.patient_id.empty() ? "unknown" : ctx.sequence.patient_id;
      row.sequence = ctx.sequence.name;
      row.frame = f.frame;
      row.source = PoseSourceName(f.source);
      row.quality = f.quality;
      row.cam_from_twin = f.cam_from_twin;
      row.cam_from_prototype = f.cam_from_twin * twin_from_prototype;
      if (auto it = contours_by_frame.find(f.frame); it != contours_by_frame.end())
        row.observed_contours = ContoursInImage(it->second, *standardiser);
      rows.push_back(row);
      const std::string path = (out / row.image).string();
      if (export_util::IsFinishedImage(path, options.size, options.size)) {
        ++result.frames_verified_existing;
        job.Advance();
        continue;
      }
      auto frame = ctx.video->Frame(f.frame);
      if (!frame.ok()) return frame.status().WithContext(ctx.sequence.name + " frame " + std::to_string(f.frame));
      const FrameStandardiser* st = &*standardiser;
      in_flight.push_back(pool.Submit([st, path, params, image = std::move(*frame)]() -> Status {
        auto warped = st->Apply(image);
        if (!warped.ok()) return warped.status();
        return export_util::WriteImageAtomic(path, *warped, params);
      }));
      ++result.frames_written;
      while (in_flight.size() > static_cast<size_t>(2 * pool.NumThreads()))
        if (Status s = drain_one(); !s.ok()) return s;
    }
    while (!in_flight.empty())
      if (Status s = drain_one(); !s.ok()) return s;
    if (job.IsCancelRequested()) return Status::Error("export cancelled; run it again to resume");
  }

  // Manifest, folds and prototype mesh.
  std::string csv =
      "image,patient_id,sequence,frame,source,inliers,inlier_ratio,reprojection_px,visible_fraction,confidence,"
      "p_r00,p_r01,p_r02,p_r10,p_r11,p_r12,p_r20,p_r21,p_r22,p_tx,p_ty,p_tz,"
      "t_r00,t_r01,t_r02,t_r10,t_r11,t_r12,t_r20,t_r21,t_r22,t_tx,t_ty,t_tz\n";
  nlohmann::json frames = nlohmann::json::array();
  std::set<std::string> patients;
  for (const Row& r : rows) {
    csv += r.image + "," + SafeName(r.patient) + "," + SafeName(r.sequence) + "," + std::to_string(r.frame) + "," +
           r.source + "," + QualityCsv(r.quality) + "," + PoseValues(r.cam_from_prototype, ",") + "," +
           PoseValues(r.cam_from_twin, ",") + "\n";
    frames.push_back({{"image", r.image},
                      {"patient_id", r.patient},
                      {"sequence", r.sequence},
                      {"frame", r.frame},
                      {"source", r.source},
                      {"quality", QualityJson(r.quality)},
                      {"cam_from_prototype", PoseJson(r.cam_from_prototype)},
                      {"cam_from_twin", PoseJson(r.cam_from_twin)}});
    if (!r.observed_contours.is_null()) frames.back()["observed_contours"] = r.observed_contours;
    patients.insert(r.patient);
  }
  const Eigen::Vector3d centroid_in_prototype =
      contexts.front().twin.prototype_from_twin.value_or(Rigid3::Identity()) * contexts.front().twin.Centroid();
  nlohmann::json manifest = {
      {"format", "twinlabel-regression-1"},
      {"size", options.size},
      {"intrinsics", IntrinsicsSources(store, sequences)},  // "calibration" or "estimated:fov=<deg>" per sequence
      {"K_default", {{(*K_default)(0, 0), 0.0, (*K_default)(0, 2)}, {0.0, (*K_default)(1, 1), (*K_default)(1, 2)}, {0, 0, 1}}},
      {"label", "cam_from_prototype: 12 values, R row-major then t (mm); OpenCV camera of K_default"},
      {"observed_contours", "per frame when drawn: structure, closed, points [[x, y], ...] in the exported image's pixels"},
      {"prototype_mesh", "prototype.ply"},
      // The reference of the pose errors (tracking/pose_errors.h, docs/metrics.md), in the prototype frame: the
      // translation error is taken at this point, the vertex error over prototype.ply's vertices.
      {"error_reference",
       {{"centroid_in_prototype",
         {centroid_in_prototype.x(), centroid_in_prototype.y(), centroid_in_prototype.z()}},
        {"vertices", "prototype_mesh"}}},
      {"frames", frames},
      {"excluded", ExclusionsJson(result.exclusions, options.filter)}};
  if (Status s = export_util::WriteTextAtomic((out / "manifest.csv").string(), csv); !s.ok()) return s;
  if (Status s = export_util::WriteTextAtomic((out / "manifest.json").string(), manifest.dump(1) + "\n"); !s.ok())
    return s;
  if (Status s = export_util::MakeDirs((out / "splits").string()); !s.ok()) return s;
  for (const std::string& held_out : patients) {
    nlohmann::json fold = {{"held_out_patient", held_out}, {"train", nlohmann::json::array()},
                           {"test", nlohmann::json::array()}};
    for (const Row& r : rows) fold[r.patient == held_out ? "test" : "train"].push_back(r.image);
    const std::string name = "splits/lopo_" + SafeName(held_out) + ".json";
    if (Status s = export_util::WriteTextAtomic((out / name).string(), fold.dump(1) + "\n"); !s.ok()) return s;
  }
  auto proto = PrototypeMesh(store, contexts.front());
  if (!proto.ok()) return proto.status().WithContext("prototype mesh");
  if (Status s = SavePly((out / "prototype.ply").string(), *proto, true); !s.ok()) return s;
  result.manifest_path = (out / "manifest.json").string();
  return result;
}

}  // namespace twinlabel
