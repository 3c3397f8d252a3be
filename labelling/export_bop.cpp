#include "labelling/export_bop.h"
#include "labelling/project_setup.h"

#include <deque>
#include <filesystem>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "assets/bop_format.h"
#include "assets/image_standardisation.h"
#include "assets/mesh_io.h"
#include "core/thread_pool.h"
#include "labelling/bop_gt_info.h"
#include "labelling/export_resume.h"
#include "labelling/export_util.h"
#include "labelling/sequence_context.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// One BOP object: some structures of one twin, its model optionally re-centred at its bounding-box centre.
struct BopObject {
  int obj_id = 0;
  int64_t twin_id = 0;
  std::vector<int> structures;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // in the twin frame (mm); model = twin shifted by -centre
  Rigid3 TwinFromModel() const { return Rigid3(Eigen::Quaterniond::Identity(), centre); }
};

// The objects of one twin, numbered from `first_id`: one merged object, or one per structure.
std::vector<BopObject> ObjectsOf(const PatientTwin& twin, int64_t twin_id, bool per_structure, int first_id) {
  std::vector<BopObject> objects;
  if (per_structure) {
    for (size_t i = 0; i < twin.structures.size(); ++i) {
      BopObject o;
      o.obj_id = first_id + static_cast<int>(i);
      o.twin_id = twin_id;
      o.structures = {static_cast<int>(i)};
      objects.push_back(o);
    }
  } else {
    BopObject merged;
    merged.obj_id = first_id;
    merged.twin_id = twin_id;
    for (size_t i = 0; i < twin.structures.size(); ++i) merged.structures.push_back(static_cast<int>(i));
    objects.push_back(merged);
  }
  return objects;
}

nlohmann::json PoseJson(const Rigid3& p) {
  const auto r = p.RotationRowMajor();
  return {{"R", std::vector<double>(r.begin(), r.end())},
          {"t", {p.translation.x(), p.translation.y(), p.translation.z()}}};
}

struct FrameOutput {
  int image_id;
  std::vector<BopGtInfo> infos;
};

Status WriteMask(const std::string& path, const std::vector<uint8_t>& mask, int width, int height) {
  const cv::Mat m(height, width, CV_8UC1, const_cast<uint8_t*>(mask.data()));
  return export_util::WriteImageAtomic(path, m);
}

}  // namespace

StatusOr<DatasetExportResult> ExportBop(const ProjectStore& store, const std::vector<SequenceRecord>& sequences,
                                        const DatasetExportOptions& options, Job& job) {
  DatasetExportResult result;
  const fs::path out(options.out_dir);
  auto loaded = LoadExportInputs(store, sequences, options.filter, &result);
  if (!loaded.ok()) return loaded.status();
  std::vector<SequenceContext>& contexts = loaded->contexts;
  const std::vector<ExportSelection>& selections = loaded->selections;
  const int64_t total = loaded->total_frames;
  job.SetTotal(total);

  // Refuse before writing anything when a scene folder holds images made with another camera or size.
  ExportSignature signature;
  signature.global = {{"format", "bop"}};
  for (const SequenceContext& ctx : contexts)
    signature.folders["train/" + BopId(static_cast<int>(ctx.sequence.id))] = {
        {"sequence_id", ctx.sequence.id}, {"camera", CameraSignature(ctx.camera)}};
  if (Status s = CheckAndRecordExportSignature(out.string(), signature); !s.ok()) return s;

  // Objects of every twin (each twin's own meshes), numbered in the order the sequences first use them.
  std::vector<BopObject> all_objects;
  std::map<int64_t, std::vector<size_t>> objects_of_twin;  // twin id -> indices into all_objects
  std::map<int64_t, const SequenceContext*> twin_owner;
  for (const SequenceContext& ctx : contexts) {
    const int64_t twin_id = ctx.twin_record.id;
    if (objects_of_twin.count(twin_id)) continue;
    twin_owner[twin_id] = &ctx;
    for (const BopObject& o : ObjectsOf(ctx.twin, twin_id, options.bop_per_structure,
                                        static_cast<int>(all_objects.size()) + 1)) {
      objects_of_twin[twin_id].push_back(all_objects.size());
      all_objects.push_back(o);
    }
  }
  if (Status s = export_util::MakeDirs((out / "models").string()); !s.ok()) return s;
  std::map<int, BopModelInfo> models_info;
  nlohmann::json objects_json = nlohmann::json::array();
  for (BopObject& obj : all_objects) {
    const PatientTwin& twin = twin_owner.at(obj.twin_id)->twin;
    TriangleMesh mesh;
    for (int s : obj.structures) mesh.Append(twin.structures[s].mesh);
    if (mesh.normals.size() != mesh.positions.size()) {
      mesh.normals.clear();
      mesh.ComputeVertexNormals();
    }
    if (options.bop_recentre && !mesh.positions.empty()) {
      Eigen::Vector3f lo = mesh.positions.front(), hi = lo;
      for (const auto& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      obj.centre = (0.5 * (lo.cast<double>() + hi.cast<double>()));
      for (auto& p : mesh.positions) p = (p.cast<double>() - obj.centre).cast<float>();
    }
    models_info[obj.obj_id] = ComputeBopModelInfo(mesh);
    const std::string path = (out / "models" / ("obj_" + BopId(obj.obj_id) + ".ply")).string();
    if (Status s = SavePly(path, mesh, true); !s.ok()) return s;
    nlohmann::json names = nlohmann::json::array();
    for (int s : obj.structures) names.push_back(twin.structures[s].name);
    objects_json.push_back({{"obj_id", obj.obj_id},
                            {"twin_id", obj.twin_id},
                            {"twin", twin_owner.at(obj.twin_id)->twin_record.name},
                            {"structures", names},
                            {"model_from_twin", PoseJson(obj.TwinFromModel().Inverse())}});
  }
  if (Status s = WriteBopModelsInfo((out / "models" / "models_info.json").string(), models_info); !s.ok()) return s;
  const CameraModel cam0 = contexts.front().camera.WithoutDistortion();
  if (Status s = WriteBopCameraJson((out / "camera.json").string(), cam0.K(), cam0.width, cam0.height); !s.ok())
    return s;
  if (Status s = export_util::WriteTextAtomic((out / "intrinsics.json").string(),  // calibration or estimated:fov=..
                                              IntrinsicsSources(store, sequences).dump(1) + "\n"); !s.ok()) return s;
  nlohmann::json scenes_json = nlohmann::json::array();
  for (const SequenceContext& ctx : contexts) {
    nlohmann::json ids = nlohmann::json::array();
    for (size_t k : objects_of_twin.at(ctx.twin_record.id)) ids.push_back(all_objects[k].obj_id);
    scenes_json.push_back({{"scene_id", ctx.sequence.id}, {"sequence", ctx.sequence.name}, {"twin_id", ctx.twin_record.id},
                           {"obj_ids", ids}});
  }
  const nlohmann::json manifest = {
      {"format", "twinlabel-bop-1"},
      {"recentred", options.bop_recentre},
      {"per_structure", options.bop_per_structure},
      {"convention", "cam_from_model = cam_from_twin * twin_from_model; a model point p_model = model_from_twin * p_twin "
                     "(model_from_twin is identity unless recentred at the bounding-box centre)"},
      {"objects", objects_json},
      {"scenes", scenes_json}};
  if (Status s = export_util::WriteTextAtomic((out / "manifest.json").string(), manifest.dump(1) + "\n"); !s.ok())
    return s;

  ThreadPool pool(options.threads);
  for (size_t si = 0; si < contexts.size(); ++si) {
    SequenceContext& ctx = contexts[si];
    const fs::path scene_dir = out / "train" / BopId(static_cast<int>(ctx.sequence.id));
    for (const char* sub : {"rgb", "mask", "mask_visib"})
      if (Status s = export_util::MakeDirs((scene_dir / sub).string()); !s.ok()) return s;
    auto undistorter = FrameStandardiser::CreateUndistorter(ctx.camera);
    if (!undistorter.ok()) return undistorter.status();
    const CameraModel pinhole = ctx.camera.WithoutDistortion();
    std::vector<BopObject> objects;
    for (size_t k : objects_of_twin.at(ctx.twin_record.id)) objects.push_back(all_objects[k]);
    BopScene scene;
    std::deque<std::future<StatusOr<FrameOutput>>> in_flight;
    // Queued tasks use `undistorter`: an early return (a failed write, a bad frame) waits for them first.
    const export_util::WaitOnExit<StatusOr<FrameOutput>> wait_in_flight(in_flight);
    auto drain_one = [&]() -> Status {
      StatusOr<FrameOutput> r = in_flight.front().get();
      in_flight.pop_front();
      job.Advance();
      if (!r.ok()) return r.status();
      scene.gt_info[r->image_id] = std::move(r->infos);
      return Status::Ok();
    };
    for (const ExportFrame& f : selections[si].frames) {
      if (job.IsCancelRequested()) break;
      const int im = static_cast<int>(f.frame);
      scene.camera[im] = {pinhole.K(), 1.0};
      for (const BopObject& obj : objects) scene.gt[im].push_back({obj.obj_id, f.cam_from_twin * obj.TwinFromModel()});
      const std::string rgb_path = (scene_dir / "rgb" / (BopId(im) + ".png")).string();
      cv::Mat frame;
      if (export_util::IsFinishedImage(rgb_path, pinhole.width, pinhole.height)) {
        ++result.frames_verified_existing;  // masks and statistics are recomputed (cheap, deterministic)
      } else {
        auto decoded = ctx.video->Frame(f.frame);
        if (!decoded.ok()) return decoded.status().WithContext(ctx.sequence.name + " frame " + std::to_string(f.frame));
        frame = std::move(*decoded);
        ++result.frames_written;
      }
      const FrameStandardiser* und = &*undistorter;
      const PatientTwin* twin = &ctx.twin;
      const std::vector<BopObject>* objs = &objects;
      in_flight.push_back(pool.Submit([=, frame = std::move(frame)]() -> StatusOr<FrameOutput> {
        if (!frame.empty()) {
          auto undistorted = und->Apply(frame);
          if (!undistorted.ok()) return undistorted.status();
          if (Status s = export_util::WriteImageAtomic(rgb_path, *undistorted); !s.ok()) return s;
        }
        RasterOptions all;
        for (const BopObject& obj : *objs) all.structures.insert(all.structures.end(), obj.structures.begin(), obj.structures.end());
        const RasterImage full = Rasterize(pinhole, f.cam_from_twin, *twin, all);
        FrameOutput fo{im, {}};
        for (size_t k = 0; k < objs->size(); ++k) {
          BopObjectMasks m = ComputeBopObject(pinhole, f.cam_from_twin, *twin, (*objs)[k].structures, full);
          const std::string name = BopId(im) + "_" + BopId(static_cast<int>(k)) + ".png";
          if (Status s = WriteMask((scene_dir / "mask" / name).string(), m.mask, pinhole.width, pinhole.height); !s.ok())
            return s;
          if (Status s = WriteMask((scene_dir / "mask_visib" / name).string(), m.mask_visib, pinhole.width,
                                   pinhole.height);
              !s.ok())
            return s;
          fo.infos.push_back(m.info);
        }
        return fo;
      }));
      while (in_flight.size() > static_cast<size_t>(2 * pool.NumThreads()))
        if (Status s = drain_one(); !s.ok()) return s;
    }
    while (!in_flight.empty())
      if (Status s = drain_one(); !s.ok()) return s;
    if (job.IsCancelRequested()) return Status::Error("export cancelled; run it again to resume");
    if (Status s = WriteBopScene(scene_dir.string(), scene); !s.ok()) return s;
  }
  result.manifest_path = (out / "manifest.json").string();
  return result;
}

}  // namespace twinlabel
