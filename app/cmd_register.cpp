#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <memory>

#include "app/command.h"
#include "app/register_io.h"
#include "app/register_learned.h"
#include "app/register_contours.h"
#include "app/register_snap.h"
#include "app/register_stereo.h"
#include "tracking/global_registration.h"
#include "tracking/icp.h"
#include "tracking/registration_metrics.h"
#include "tracking/landmark_registration.h"
#include "tracking/prototype_registration.h"
#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "assets/twin_io.h"
#include "labelling/project_store.h"

namespace twinlabel::app {
namespace {

struct IcpArgs {
  std::string source, target, init, method = "plane";
  double max_distance = 10.0;
  int iterations = 50;
  double trim = 1.0;
  bool multi_scale = false, json = false;
};

struct GlobalArgs {
  std::string source, target;
  double voxel = 0;
  uint32_t seed = 1;
  bool json = false;
};

struct LandmarkArgs {
  std::string pairs;
  bool scale = false, json = false;
};

struct CanonicalArgs {
  std::string twin, prototype, out, residual_ply, project;
  int64_t twin_id = 0;
  bool mirror = false, no_scale = false, json = false;
};

// The project's twin record that TWIN names: --twin-id when given, else the one whose description resolves to
// the same file or folder.
StatusOr<int64_t> FindProjectTwin(const ProjectStore& store, const std::string& twin_path, int64_t twin_id) {
  auto twins = store.ListTwins();
  if (!twins.ok()) return twins.status();
  std::string listing;
  std::error_code ec;
  const std::filesystem::path wanted = std::filesystem::weakly_canonical(twin_path, ec);
  // The same twin: the same path, or a description file and the folder holding it.
  auto same = [&](const std::filesystem::path& stored) {
    return stored == wanted || (stored.parent_path() == wanted && !std::filesystem::is_directory(stored, ec)) ||
           (wanted.parent_path() == stored && !std::filesystem::is_directory(wanted, ec));
  };
  for (const TwinRecord& t : *twins) {
    if (twin_id > 0 ? t.id == twin_id
                    : same(std::filesystem::weakly_canonical(store.ResolvePath(t.description_path), ec))) {
      return t.id;
    }
    listing += "\n  " + std::to_string(t.id) + ": " + t.name + " (" + t.description_path + ")";
  }
  if (twins->empty()) return Status::Error("the project has no twin to store the registration in");
  return Status::Error((twin_id > 0 ? "the project has no twin " + std::to_string(twin_id)
                                    : "the project has no twin loaded from " + twin_path) +
                       "; its twins (choose one with --twin-id):" + listing);
}

struct AlignArgs {
  std::string source, target;
  double max_distance = 0;
  bool json = false;
};

// The parenchyma of a twin (file or folder), or all its structures merged when none has that role.
StatusOr<TriangleMesh> TwinSurface(const std::string& path) {
  auto twin = LoadTwin(path);
  if (!twin.ok()) return twin.status().WithContext(path);
  const int i = twin->FindRole(StructureRole::kParenchyma);
  if (i >= 0) return twin->structures[static_cast<size_t>(i)].mesh;
  TriangleMesh all;
  for (const auto& s : twin->structures) all.Append(s.mesh);
  return all;
}

int RunCanonical(const CanonicalArgs& a) {
  // --project: checked before the work, so that a mistake costs nothing and nothing is written.
  std::unique_ptr<ProjectStore> store;
  int64_t project_twin = 0;
  if (!a.project.empty()) {
    if (a.mirror) {
      return Fail("--mirror registers the twin's mirror image, which no rigid prototype_from_twin describes: give a "
                  "right-kidney prototype with --prototype instead to store the result in a project");
    }
    auto opened = ProjectStore::Open(a.project, OpenMode::kReadWrite);
    if (!opened.ok()) return Fail(opened.status().WithContext(a.project));
    store = std::move(*opened);
    auto found = FindProjectTwin(*store, a.twin, a.twin_id);
    if (!found.ok()) return Fail(found.status().WithContext(a.project));
    project_twin = *found;
  } else if (a.twin_id > 0) {
    return Fail("--twin-id needs --project");
  }
  auto twin = TwinSurface(a.twin);
  if (!twin.ok()) return Fail(twin.status());
  TriangleMesh prototype;
  if (a.prototype.empty()) {
    const PatientTwin p = MakePrototypeKidney();
    prototype = p.structures[static_cast<size_t>(p.FindRole(StructureRole::kParenchyma))].mesh;
  } else {
    auto p = TwinSurface(a.prototype);
    if (!p.ok()) return Fail(p.status());
    prototype = *p;
  }
  PrototypeRegistrationOptions o;
  o.mirror_twin = a.mirror;
  o.estimate_scale = !a.no_scale;
  auto r = RegisterToPrototype(*twin, prototype, o);
  if (!r.ok()) return Fail(r.status());
  nlohmann::json doc;
  doc["prototype_from_twin"] = PoseJson(r->prototype_from_twin);
  doc["R"] = doc["prototype_from_twin"]["R"];
  doc["t"] = doc["prototype_from_twin"]["t"];
  doc["prototype"] = a.prototype.empty() ? "default (MakePrototypeKidney)" : a.prototype;
  doc["scale"] = r->scale;
  doc["hypothesis"] = r->hypothesis;
  doc["icp_direction"] = r->backward ? "backward" : "forward";
  doc["rms_coarse"] = r->coarse_rms;
  doc["rms_forward"] = r->forward_rms;
  doc["rms_backward"] = r->backward_rms;
  doc["rms_rigid"] = r->rigid_rms;
  doc["icp_iterations"] = r->icp_iterations;
  doc["rms_before_nonrigid"] = r->nonrigid.rms_before;
  doc["rms_after_nonrigid"] = r->nonrigid.rms_after;
  doc["nonrigid_iterations"] = r->nonrigid.iterations;
  doc["iterations"] = r->icp_iterations + r->nonrigid.iterations;
  doc["mirrored"] = r->mirrored;
  if (r->mirrored) {
    const Eigen::Matrix3d& M = r->mirror_linear;
    doc["mirror"] = {{"linear", {M(0, 0), M(0, 1), M(0, 2), M(1, 0), M(1, 1), M(1, 2), M(2, 0), M(2, 1), M(2, 2)}},
                     {"offset", {r->mirror_offset.x(), r->mirror_offset.y(), r->mirror_offset.z()}}};
  }
  const PointErrors shape = SummariseErrors(r->twin_vertex_distance_mm);
  doc["shape_difference_mm"] = {{"mean", shape.mean}, {"rms", shape.rms}, {"max", shape.max}};
  doc["time_ms"] = r->time_ms;
  doc["units"] = "mm";
  if (!a.residual_ply.empty()) {
    TriangleMesh coloured = *twin;
    coloured.colors = DistanceColors(r->twin_vertex_distance_mm, std::max(1.0, 2.0 * shape.rms));
    if (Status s = SavePly(a.residual_ply, coloured); !s.ok()) return Fail(s.WithContext(a.residual_ply));
    doc["residual_ply"] = a.residual_ply;
    doc["residual_colour_max_mm"] = std::max(1.0, 2.0 * shape.rms);
  }
  if (store) {
    if (Status s = store->SetTwinPrototype(project_twin, r->prototype_from_twin); !s.ok())
      return Fail(s.WithContext(a.project));
    doc["stored_in_project"] = a.project;
    doc["twin_id"] = project_twin;
  }
  if (!a.out.empty()) {
    std::ofstream out(a.out);
    if (!(out << doc.dump(2) << "\n")) return Fail("cannot write " + a.out);
  }
  return PrintRegistration(doc, a.json);
}

int RunAlign(const AlignArgs& a) {
  auto src = LoadRegistrationCloud(a.source);
  if (!src.ok()) return Fail(src.status().WithContext(a.source));
  auto dst = LoadRegistrationCloud(a.target);
  if (!dst.ok()) return Fail(dst.status().WithContext(a.target));
  AlignOptions o;
  o.icp_max_distance_mm = a.max_distance;
  if (!o.Check()) return Fail("--max-distance must be >= 0 (0 = automatic)");
  auto r = AlignPointSets(src->points, dst->points, o);
  if (!r.ok()) return Fail(r.status());
  nlohmann::json doc = PoseJson(r->target_from_source);
  doc["rmse"] = r->rmse;
  doc["fitness"] = r->fitness;
  doc["iterations"] = r->iterations;
  doc["symmetric_rms"] = r->symmetric_rms;
  doc["hypothesis"] = r->hypothesis;
  return PrintRegistration(doc, a.json);
}

int RunIcp(const IcpArgs& a) {
  IcpOptions o;
  if (a.method == "point") o.method = IcpMethod::kPointToPoint;
  else if (a.method == "plane") o.method = IcpMethod::kPointToPlane;
  else if (a.method == "symmetric") o.method = IcpMethod::kSymmetric;
  else return Fail("--method must be point, plane or symmetric");
  o.max_correspondence_mm = a.max_distance;
  o.max_iterations = a.iterations;
  o.trim_fraction = a.trim;
  o.multi_scale = a.multi_scale;
  Rigid3 init;
  if (!a.init.empty()) {
    auto p = ReadPoseJson(a.init);
    if (!p.ok()) return Fail(p.status());
    init = *p;
  }
  auto src = LoadRegistrationCloud(a.source);
  if (!src.ok()) return Fail(src.status().WithContext(a.source));
  auto dst = LoadRegistrationCloud(a.target);
  if (!dst.ok()) return Fail(dst.status().WithContext(a.target));
  auto r = RegisterIcp(src->points, dst->points, init, o, dst->normals, src->normals);
  if (!r.ok()) return Fail(r.status());
  nlohmann::json doc = PoseJson(r->target_from_source);
  doc["rmse"] = r->rmse;
  doc["fitness"] = r->fitness;
  doc["iterations"] = r->iterations;
  doc["converged"] = r->converged;
  return PrintRegistration(doc, a.json);
}

int RunGlobal(const GlobalArgs& a) {
  GlobalRegistrationOptions o;
  o.voxel_mm = a.voxel;
  o.seed = a.seed;
  if (!o.Check()) return Fail("--voxel must be >= 0 (0 = automatic)");
  auto src = LoadRegistrationCloud(a.source);
  if (!src.ok()) return Fail(src.status().WithContext(a.source));
  auto dst = LoadRegistrationCloud(a.target);
  if (!dst.ok()) return Fail(dst.status().WithContext(a.target));
  auto r = RegisterGlobal(src->points, dst->points, o, dst->normals);
  if (!r.ok()) return Fail(r.status());
  nlohmann::json doc = PoseJson(r->target_from_source);
  doc["rmse"] = r->rmse;
  doc["fitness"] = r->fitness;
  doc["iterations"] = r->icp_iterations;
  doc["voxel_mm"] = r->voxel_mm;
  doc["correspondences"] = r->correspondences;
  doc["ransac_inliers"] = r->ransac_inliers;
  doc["ransac_iterations"] = r->ransac_iterations;
  doc["time_ms"] = r->timing.total_ms;
  doc["timing_ms"] = {{"downsample", r->timing.downsample_ms}, {"features", r->timing.features_ms},
                      {"matching", r->timing.matching_ms},     {"ransac", r->timing.ransac_ms},
                      {"verify", r->timing.verify_ms},         {"refine", r->timing.refine_ms}};
  return PrintRegistration(doc, a.json);
}

template <int N>
Eigen::Matrix<double, N, 1> ReadVector(const nlohmann::json& v, const char* what) {
  if (!v.is_array() || v.size() != N)
    throw std::runtime_error(std::string(what) + " must be an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out[i] = v.at(static_cast<size_t>(i)).get<double>();
  return out;
}

// K as 9 numbers (row-major) or as 3 rows of 3.
Eigen::Matrix3d ReadK(const nlohmann::json& k) {
  nlohmann::json flat = nlohmann::json::array();
  if (k.is_array() && k.size() == 3 && k[0].is_array())
    for (const auto& row : k)
      for (const auto& x : row) flat.push_back(x);
  else
    flat = k;
  const Eigen::Matrix<double, 9, 1> v = ReadVector<9>(flat, "\"K\"");
  Eigen::Matrix3d K;
  K << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return K;
}

nlohmann::json Residuals(const std::vector<double>& r) { return nlohmann::json(r); }

int RunLandmarks(const LandmarkArgs& a) {
  std::ifstream in(a.pairs);
  if (!in) return Fail("cannot open " + a.pairs);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    return Fail(a.pairs + ": not JSON (" + e.what() + ")");
  }
  const bool has3d = doc.contains("pairs3d"), has2d = doc.contains("pairs2d");
  if (has3d == has2d)
    return Fail(a.pairs + ": expected exactly one of \"pairs3d\" [{\"source\": [x,y,z], \"target\": [x,y,z]}] or "
                          "\"pairs2d\" [{\"pixel\": [u,v], \"point\": [x,y,z]}] with \"K\"");
  try {
    if (has3d) {
      std::vector<Eigen::Vector3d> source, target;
      for (const auto& p : doc.at("pairs3d")) {
        source.push_back(ReadVector<3>(p.at("source"), "\"source\""));
        target.push_back(ReadVector<3>(p.at("target"), "\"target\""));
      }
      PointPairRegistrationOptions o;
      o.estimate_scale = a.scale;
      auto r = RegisterPointPairs(source, target, o);
      if (!r.ok()) return Fail(r.status().WithContext(a.pairs));
      nlohmann::json out = PoseJson(r->target_from_source);
      out["kind"] = "pairs3d";
      out["pairs"] = source.size();
      out["fre"] = r->fre_mm;
      out["rmsd"] = r->fre_mm;
      out["max_residual"] = r->max_residual_mm;
      out["residuals"] = Residuals(r->residuals_mm);
      out["units"] = "mm";
      if (a.scale) out["scale"] = r->scale;
      return PrintRegistration(out, a.json);
    }
    if (!doc.contains("K")) return Fail(a.pairs + ": \"pairs2d\" needs the camera matrix \"K\" (9 numbers, row-major)");
    if (a.scale) return Fail("--scale applies to 3D pairs only");
    const Eigen::Matrix3d K = ReadK(doc.at("K"));
    std::vector<Eigen::Vector2d> pixels;
    std::vector<Eigen::Vector3d> points;
    for (const auto& p : doc.at("pairs2d")) {
      pixels.push_back(ReadVector<2>(p.at("pixel"), "\"pixel\""));
      points.push_back(ReadVector<3>(p.at("point"), "\"point\""));
    }
    auto r = RegisterPixelPoints(pixels, points, K);
    if (!r.ok()) return Fail(r.status().WithContext(a.pairs));
    nlohmann::json out = PoseJson(r->cam_from_source);
    out["kind"] = "pairs2d";
    out["pairs"] = pixels.size();
    out["rmsd"] = r->rmsd_px;
    out["max_residual"] = r->max_residual_px;
    out["residuals"] = Residuals(r->residuals_px);
    out["units"] = "px";
    return PrintRegistration(out, a.json);
  } catch (const std::exception& e) {
    return Fail(a.pairs + ": " + e.what());
  }
}

}  // namespace

void SetupRegister(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto a = std::make_shared<IcpArgs>();
  CLI::App* icp = command.add_subcommand("icp", "rigid ICP: prints target_from_source with rmse, fitness, iterations");
  icp->add_option("SOURCE", a->source, "point set or mesh (PLY/XYZ/any mesh format)")->required();
  icp->add_option("TARGET", a->target, "point set or mesh")->required();
  icp->add_option("--init", a->init, "initial target_from_source as {\"R\": [9], \"t\": [3]} JSON");
  icp->add_option("--method", a->method, "point | plane | symmetric")->capture_default_str();
  icp->add_option("--max-distance", a->max_distance, "correspondence distance (mm)")->capture_default_str();
  icp->add_option("--iterations", a->iterations, "iteration cap per scale")->capture_default_str();
  icp->add_option("--trim", a->trim, "keep this fraction of the closest pairs")->capture_default_str();
  icp->add_flag("--multi-scale", a->multi_scale, "coarse-to-fine distances (x4, x2, x1)");
  icp->add_flag("--json", a->json, "print one JSON document");

  auto g = std::make_shared<GlobalArgs>();
  CLI::App* global = command.add_subcommand(
      "global", "global registration without an initial pose (FPFH + RANSAC, then point-to-plane ICP)");
  global->add_option("SOURCE", g->source, "point set or mesh (PLY/XYZ/any mesh format)")->required();
  global->add_option("TARGET", g->target, "point set or mesh")->required();
  global->add_option("--voxel", g->voxel, "downsampling voxel (mm); 0 = 2.5 % of the larger bounding-box diagonal")
      ->capture_default_str();
  global->add_option("--seed", g->seed, "RANSAC seed (the result is deterministic for a seed)")->capture_default_str();
  global->add_flag("--json", g->json, "print one JSON document");

  auto l = std::make_shared<LandmarkArgs>();
  CLI::App* landmarks = command.add_subcommand(
      "landmarks", "pose from landmark pairs: 3D-3D (Kabsch) or pixel-3D (PnP); prints fre/rmsd and residuals");
  landmarks->add_option("--pairs", l->pairs,
                        "PAIRS.json: {\"pairs3d\": [{\"source\": [x,y,z], \"target\": [x,y,z]}]} or "
                        "{\"pairs2d\": [{\"pixel\": [u,v], \"point\": [x,y,z]}], \"K\": [9]}")
      ->required();
  landmarks->add_flag("--scale", l->scale, "3D pairs: also estimate a uniform scale (Umeyama)");
  landmarks->add_flag("--json", l->json, "print one JSON document");

  auto learned_run = std::make_shared<std::function<int()>>();
  CLI::App* learned = SetupRegisterLearned(command, learned_run.get());

  auto c = std::make_shared<CanonicalArgs>();
  CLI::App* canonical = command.add_subcommand(
      "canonical", "twin -> shape prototype: canonical frames, ICP forward/backward, non-rigid ICP; prints "
                   "prototype_from_twin and the fit figures");
  canonical->add_option("TWIN", c->twin, "twin (description, folder or mesh); its parenchyma is registered")->required();
  canonical->add_option("--prototype", c->prototype, "prototype twin or mesh (default: the generator's mean kidney)");
  canonical->add_option("--out", c->out, "also write the result document to this JSON file");
  canonical->add_option("--residual-ply", c->residual_ply, "write the twin coloured by its distance to the prototype");
  canonical->add_flag("--mirror", c->mirror, "the twin is the other side's kidney: reflect it first");
  canonical->add_flag("--no-scale", c->no_scale, "do not estimate a uniform scale");
  canonical->add_option("--project", c->project,
                        "store prototype_from_twin in this project's record of TWIN (exports then use it)");
  canonical->add_option("--twin-id", c->twin_id, "with --project: the twin record to store it in (default: the "
                                                 "one loaded from TWIN)");
  canonical->add_flag("--json", c->json, "print one JSON document");

  auto al = std::make_shared<AlignArgs>();
  CLI::App* align = command.add_subcommand("align", "PCA + ICP between any two meshes or point sets; prints "
                                                    "target_from_source with rmse, fitness, iterations");
  align->add_option("SOURCE", al->source, "point set or mesh")->required();
  align->add_option("TARGET", al->target, "point set or mesh")->required();
  align->add_option("--max-distance", al->max_distance, "final ICP distance (mm); 0 = 2 % of the target diagonal")
      ->capture_default_str();
  align->add_flag("--json", al->json, "print one JSON document");

  auto stereo_run = std::make_shared<std::function<int()>>();
  CLI::App* stereo = SetupRegisterStereo(command, stereo_run.get());

  auto snap_run = std::make_shared<std::function<int()>>();
  CLI::App* snap = SetupRegisterSnap(command, snap_run.get());

  auto contours_run = std::make_shared<std::function<int()>>();
  CLI::App* contours = SetupRegisterContours(command, contours_run.get());

  run = [a, g, l, c, al, icp, global, landmarks, canonical, align, learned, learned_run, stereo, stereo_run, snap,
         snap_run, contours, contours_run]() {
    if (icp->parsed()) return RunIcp(*a);
    if (canonical->parsed()) return RunCanonical(*c);
    if (align->parsed()) return RunAlign(*al);
    if (learned->parsed()) return (*learned_run)();
    if (global->parsed()) return RunGlobal(*g);
    if (landmarks->parsed()) return RunLandmarks(*l);
    if (stereo->parsed()) return (*stereo_run)();
    if (snap->parsed()) return (*snap_run)();
    if (contours->parsed()) return (*contours_run)();
    return Fail("choose a registration: icp, global, canonical, align, stereo, landmarks, learned, snap, contours");
  };
}

}  // namespace twinlabel::app
