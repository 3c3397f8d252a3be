#include <fstream>
#include <memory>

#include "app/command.h"
#include "assets/mesh_io.h"
#include "tracking/icp.h"

namespace twinlabel::app {
namespace {

struct IcpArgs {
  std::string source, target, init, method = "plane";
  double max_distance = 10.0;
  int iterations = 50;
  double trim = 1.0;
  bool multi_scale = false, json = false;
};

// {"R": [9 row-major], "t": [3]} or the first frame of a pose-track JSON.
StatusOr<Rigid3> ReadPoseJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  try {
    nlohmann::json doc = nlohmann::json::parse(in);
    if (doc.contains("frames") && !doc["frames"].empty()) doc = doc["frames"][0];
    std::array<double, 9> r{};
    for (int i = 0; i < 9; ++i) r[i] = doc.at("R").at(i).get<double>();
    const auto& t = doc.at("t");
    return Rigid3::FromRowMajor(r, Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
  } catch (const std::exception& e) {
    return Status::Error(path + ": expected {\"R\": [9], \"t\": [3]} (" + e.what() + ")");
  }
}

StatusOr<std::pair<std::vector<Eigen::Vector3d>, std::vector<Eigen::Vector3d>>> Points(const std::string& path) {
  auto cloud = LoadPointCloud(path);
  if (!cloud.ok()) return cloud.status();
  std::vector<Eigen::Vector3d> pts, normals;
  for (const auto& p : cloud->positions) pts.push_back(p.cast<double>());
  if (cloud->normals.size() == cloud->positions.size())
    for (const auto& n : cloud->normals) normals.push_back(n.cast<double>().normalized());
  return std::make_pair(pts, normals);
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
  auto src = Points(a.source);
  if (!src.ok()) return Fail(src.status().WithContext(a.source));
  auto dst = Points(a.target);
  if (!dst.ok()) return Fail(dst.status().WithContext(a.target));
  auto r = RegisterIcp(src->first, dst->first, init, o, dst->second, src->second);
  if (!r.ok()) return Fail(r.status());
  const auto R = r->target_from_source.RotationRowMajor();
  const Eigen::Vector3d& t = r->target_from_source.translation;
  const nlohmann::json doc = {{"R", std::vector<double>(R.begin(), R.end())},
                              {"t", {t.x(), t.y(), t.z()}},
                              {"rmse", r->rmse},
                              {"fitness", r->fitness},
                              {"iterations", r->iterations},
                              {"converged", r->converged}};
  if (a.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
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
  std::vector<CLI::App*> later;
  for (const char* name : {"global", "canonical", "align", "stereo", "landmarks", "learned"}) {
    CLI::App* sub = command.add_subcommand(name, std::string(name) + " registration (not implemented yet)");
    sub->allow_extras();
    later.push_back(sub);
  }
  run = [a, icp, later]() {
    if (icp->parsed()) return RunIcp(*a);
    for (CLI::App* sub : later)
      if (sub->parsed()) return NotImplemented("register " + sub->get_name());
    return Fail("choose a registration: icp, global, canonical, align, stereo, landmarks, learned");
  };
}

}  // namespace twinlabel::app
