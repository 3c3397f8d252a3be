#include "tracking/twin_cloud_registration.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/mesh.h"
#include "tracking/outlier_filter.h"
#include "tracking/point_kdtree.h"
#include "tracking/registration_metrics.h"
#include "tracking/stereo_registration.h"
#include "tracking/voxel_downsample.h"

namespace twinlabel {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The twin samples whose outward normal faces the camera at the origin, in the camera frame.
std::vector<Eigen::Vector3d> FacingSide(const std::vector<Eigen::Vector3d>& pts,
                                        const std::vector<Eigen::Vector3d>& normals, const Rigid3& cam_from_twin) {
  std::vector<Eigen::Vector3d> facing;
  const Eigen::Matrix3d R = cam_from_twin.RotationMatrix();
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = cam_from_twin * pts[i];
    if ((R * normals[i]).dot(p) < 0) facing.push_back(p);
  }
  return facing;
}

double Support(const std::vector<Eigen::Vector3d>& cloud, const std::vector<Eigen::Vector3d>& pts,
               const std::vector<Eigen::Vector3d>& normals, const Rigid3& cam_from_twin, double reach_mm,
               double* rmse) {
  const std::vector<Eigen::Vector3d> facing = FacingSide(pts, normals, cam_from_twin);
  if (facing.empty() || cloud.empty()) {
    if (rmse) *rmse = 0;
    return 0;
  }
  const SurfaceFit fit = FitToSurface(cloud, Point3Tree(facing), Rigid3::Identity(), reach_mm);
  if (rmse) *rmse = fit.rmse;
  return fit.fitness;
}

}  // namespace

bool TwinCloudGlobalOptions::Check() const {
  return global.Check() && twin_samples >= 100 && cluster_link_mm >= 0 && hypotheses >= 1 && refine_voxel_mm >= 0 &&
         refine.Check() && visible_reach_mm > 0 && min_visible_fitness >= 0 && min_visible_fitness <= 1 &&
         min_margin >= 0;
}

double VisibleFitness(const std::vector<Eigen::Vector3d>& cloud_in_cam, const PatientTwin& twin,
                      const Rigid3& cam_from_twin, const TwinCloudGlobalOptions& options, double* rmse) {
  std::vector<Eigen::Vector3d> pts, normals;
  if (!SampleTwinSurface(twin, options.structures, options.twin_samples, &pts, &normals).ok()) return 0;
  return Support(cloud_in_cam, pts, normals, cam_from_twin, options.visible_reach_mm, rmse);
}

StatusOr<TwinCloudGlobalResult> RegisterTwinToCloudGlobal(const std::vector<Eigen::Vector3d>& cloud_in_cam,
                                                          const PatientTwin& twin,
                                                          const TwinCloudGlobalOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.Check()) return Status::Error("invalid global registration options");
  std::vector<Eigen::Vector3d> twin_pts, twin_normals;
  if (Status s = SampleTwinSurface(twin, options.structures, options.twin_samples, &twin_pts, &twin_normals); !s.ok())
    return s;
  TwinCloudGlobalResult result;
  result.cloud_points = cloud_in_cam.size();
  // The cloud thinned to voxels of half the link distance (lossless for the linking, and stereo noise is coarser),
  // then its largest linked cluster.
  std::vector<Eigen::Vector3d> cloud;
  if (options.cluster_link_mm > 0) {
    const std::vector<Eigen::Vector3d> fine = VoxelDownsample(cloud_in_cam, 0.5 * options.cluster_link_mm).points;
    const std::vector<bool> keep = LargestClusterFlags(fine, options.cluster_link_mm);
    result.cloud_voxels = fine.size();
    for (size_t i = 0; i < fine.size(); ++i)
      if (keep[i]) cloud.push_back(fine[i]);
  } else {
    cloud = cloud_in_cam;
    result.cloud_voxels = cloud.size();
  }
  result.cloud_voxels_kept = cloud.size();
  result.clean_ms = MsSince(start);
  BoundingBox bounds;
  for (const auto& p : twin_pts) bounds.Extend(p);
  // Stereo depth noise is millimetres: the search and the judging run on the cloud thinned to refine_voxel, which
  // loses nothing that the noise has not blurred already.
  const double refine_voxel = options.refine_voxel_mm > 0 ? options.refine_voxel_mm : bounds.Diagonal() / 60.0;
  const std::vector<Eigen::Vector3d> thinned = VoxelDownsample(cloud, refine_voxel).points;
  GlobalRegistrationOptions go = options.global;
  if (go.voxel_mm <= 0) go.voxel_mm = 0.025 * bounds.Diagonal();
  auto t0 = std::chrono::steady_clock::now();
  auto g = RegisterGlobal(twin_pts, thinned, go, {});
  if (!g.ok()) return g.status();
  result.search_ms = MsSince(t0);
  t0 = std::chrono::steady_clock::now();
  result.global = *g;
  result.voxel_mm = g->voxel_mm;

  // Refine the answer and the next distinct hypotheses by ICP of the cloud onto the twin, then judge each by how
  // much of the cloud lies on the side of the twin the camera sees.
  std::vector<Rigid3> starts = {g->target_from_source};
  for (const Rigid3& h : g->hypotheses) {
    if (static_cast<int>(starts.size()) >= options.hypotheses) break;
    const bool repeat = std::any_of(starts.begin(), starts.end(), [&](const Rigid3& s) {
      return RotationDistance(s, h) < 10 * M_PI / 180 && TranslationDistance(s, h) < 3 * g->voxel_mm;
    });
    if (!repeat) starts.push_back(h);
  }
  // Judged after a short ICP on a subsample; only the winner is refined to convergence on the thinned cloud.
  std::vector<Eigen::Vector3d> probe;
  const size_t stride = std::max<size_t>(1, thinned.size() / 1500);
  for (size_t i = 0; i < thinned.size(); i += stride) probe.push_back(thinned[i]);
  IcpOptions quick = options.refine;
  quick.max_iterations = std::min(quick.max_iterations, 20);
  struct Judged {
    Rigid3 cam_from_twin;
    double support = 0;
  };
  std::vector<Judged> judged;
  for (const Rigid3& cam_from_twin : starts) {
    auto icp = RegisterIcp(probe, twin_pts, cam_from_twin.Inverse(), quick, twin_normals);
    if (!icp.ok()) continue;
    Judged j;
    j.cam_from_twin = icp->target_from_source.Inverse();
    j.support = Support(probe, twin_pts, twin_normals, j.cam_from_twin, options.visible_reach_mm, nullptr);
    judged.push_back(j);
  }
  if (judged.empty()) return Status::Error("global registration: no hypothesis could be refined");
  std::stable_sort(judged.begin(), judged.end(), [](const Judged& a, const Judged& b) { return a.support > b.support; });
  auto refined = RegisterIcp(thinned, twin_pts, judged.front().cam_from_twin.Inverse(), options.refine, twin_normals);
  if (!refined.ok()) return Status::Error("global registration: the final ICP failed: " + refined.status().message());
  const Judged best{refined->target_from_source.Inverse(), 0};
  for (size_t k = 1; k < judged.size(); ++k) {
    const Judged& other = judged[k];
    if (RotationDistance(other.cam_from_twin, best.cam_from_twin) < 5 * M_PI / 180 &&
        TranslationDistance(other.cam_from_twin, best.cam_from_twin) < g->voxel_mm)
      continue;  // converged onto the same pose
    result.runner_up_fitness = other.support;
    break;
  }
  result.cam_from_twin = best.cam_from_twin;
  result.hypotheses_judged = static_cast<int>(judged.size());
  result.visible_fitness = Support(cloud, twin_pts, twin_normals, best.cam_from_twin, options.visible_reach_mm,
                                   &result.rmse);
  result.trusted = result.visible_fitness >= options.min_visible_fitness &&
                   result.visible_fitness - result.runner_up_fitness >= options.min_margin;
  result.judge_ms = MsSince(t0);
  result.time_ms = MsSince(start);
  return result;
}

}  // namespace twinlabel
