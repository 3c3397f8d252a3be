#include "labelling/export_bop.h"
#include "labelling/project_setup.h"

#include <deque>
#include <filesystem>
#include <future>
#include <opencv2/imgcodecs.hpp>

#include "assets/bop_format.h"
#include "assets/image_standardisation.h"
#include "assets/mesh_io.h"
#include "core/thread_pool.h"
#include "labelling/bop_gt_info.h"
#include "labelling/export_util.h"
#include "labelling/sequence_context.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// One BOP object: the structures it is made of.
struct BopObject {
  int obj_id;
  std::vector<int> structures;
};

std::vector<BopObject> ObjectsOf(const PatientTwin& twin, bool per_structure) {
  std::vector<BopObject> objects;
  if (per_structure) {
    for (size_t i = 0; i < twin.structures.size(); ++i) objects.push_back({static_cast<int>(i) + 1, {static_cast<int>(i)}});
  } else {
    BopObject merged{1, {}};
    for (size_t i = 0; i < twin.structures.size(); ++i) merged.structures.push_back(static_cast<int>(i));
    objects.push_back(merged);
  }
  return objects;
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
  if (contexts.front().twin_record.id != contexts.back().twin_record.id && !options.bop_per_structure)
    return Status::Error("BOP export of several twins needs one object per twin; export one sequence at a time");
  job.SetTotal(total);

  // Models of the first sequence's twin, in the twin frame (not re-centred, so every object's pose is cam_from_twin).
  const PatientTwin& twin0 = contexts.front().twin;
  const std::vector<BopObject> objects = ObjectsOf(twin0, options.bop_per_structure);
  if (Status s = export_util::MakeDirs((out / "models").string()); !s.ok()) return s;
  std::map<int, BopModelInfo> models_info;
  for (const BopObject& obj : objects) {
    TriangleMesh mesh;
    for (int s : obj.structures) mesh.Append(twin0.structures[s].mesh);
    if (mesh.normals.size() != mesh.positions.size()) {
      mesh.normals.clear();
      mesh.ComputeVertexNormals();
    }
    models_info[obj.obj_id] = ComputeBopModelInfo(mesh);
    const std::string path = (out / "models" / ("obj_" + BopId(obj.obj_id) + ".ply")).string();
    if (Status s = SavePly(path, mesh, true); !s.ok()) return s;
  }
  if (Status s = WriteBopModelsInfo((out / "models" / "models_info.json").string(), models_info); !s.ok()) return s;
  const CameraModel cam0 = contexts.front().camera.WithoutDistortion();
  if (Status s = WriteBopCameraJson((out / "camera.json").string(), cam0.K(), cam0.width, cam0.height); !s.ok())
    return s;
  if (Status s = export_util::WriteTextAtomic((out / "intrinsics.json").string(),  // calibration or estimated:fov=..
                                              IntrinsicsSources(store, sequences).dump(1) + "\n"); !s.ok()) return s;

  ThreadPool pool(options.threads);
  for (size_t si = 0; si < contexts.size(); ++si) {
    SequenceContext& ctx = contexts[si];
    const fs::path scene_dir = out / "train" / BopId(static_cast<int>(ctx.sequence.id));
    for (const char* sub : {"rgb", "mask", "mask_visib"})
      if (Status s = export_util::MakeDirs((scene_dir / sub).string()); !s.ok()) return s;
    auto undistorter = FrameStandardiser::CreateUndistorter(ctx.camera);
    if (!undistorter.ok()) return undistorter.status();
    const CameraModel pinhole = ctx.camera.WithoutDistortion();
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
      for (const BopObject& obj : objects) scene.gt[im].push_back({obj.obj_id, f.cam_from_twin});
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
      in_flight.push_back(pool.Submit([=, frame = std::move(frame)]() -> StatusOr<FrameOutput> {
        if (!frame.empty()) {
          auto undistorted = und->Apply(frame);
          if (!undistorted.ok()) return undistorted.status();
          if (Status s = export_util::WriteImageAtomic(rgb_path, *undistorted); !s.ok()) return s;
        }
        RasterOptions all;
        for (const BopObject& obj : objects) all.structures.insert(all.structures.end(), obj.structures.begin(), obj.structures.end());
        const RasterImage full = Rasterize(pinhole, f.cam_from_twin, *twin, all);
        FrameOutput fo{im, {}};
        for (size_t k = 0; k < objects.size(); ++k) {
          BopObjectMasks m = ComputeBopObject(pinhole, f.cam_from_twin, *twin, objects[k].structures, full);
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
  result.manifest_path = (out / "train").string();
  return result;
}

}  // namespace twinlabel
