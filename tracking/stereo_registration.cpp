#include "tracking/stereo_registration.h"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "tracking/point_kdtree.h"
#include "tracking/registration_metrics.h"
#include "tracking/twin_view.h"
#include "tracking/voxel_downsample.h"

namespace twinlabel {
namespace {

std::vector<int> RegisteredStructures(const PatientTwin& twin, const std::vector<int>& requested) {
  if (!requested.empty()) return requested;
  std::vector<int> all;
  for (size_t i = 0; i < twin.structures.size(); ++i)
    if (twin.structures[i].visible) all.push_back(static_cast<int>(i));
  return all;
}

}  // namespace

cv::Mat TwinRegionMask(const CameraModel& camera, const PatientTwin& twin, const Rigid3& cam_from_twin, int dilate_px,
                       const std::vector<int>& structures) {
  TwinViewOptions o;
  o.erode_px = 0;
  o.structures = structures;
  TwinView view(camera, twin, o);
  view.Render(cam_from_twin);
  cv::Mat mask = view.FeatureMask();
  if (dilate_px > 0)
    cv::dilate(mask, mask,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilate_px + 1, 2 * dilate_px + 1)));
  return mask;
}

Status SampleTwinSurface(const PatientTwin& twin, const std::vector<int>& structures, int count,
                         std::vector<Eigen::Vector3d>* points, std::vector<Eigen::Vector3d>* normals) {
  const std::vector<int> chosen = RegisteredStructures(twin, structures);
  TriangleMesh surface;
  for (int i : chosen) {
    if (i < 0 || i >= static_cast<int>(twin.structures.size()))
      return Status::Error("structure index " + std::to_string(i) + " is not in the twin (" +
                           std::to_string(twin.structures.size()) + " structures)");
    surface.Append(twin.structures[static_cast<size_t>(i)].mesh);
  }
  if (surface.faces.empty()) return Status::Error("the twin has no surface to register to (no faces)");
  *points = surface.SamplePoints(static_cast<size_t>(count), 1, normals);
  return Status::Ok();
}

StatusOr<StereoCloud> ComputeTwinStereoCloud(const cv::Mat& left, const cv::Mat& right, const Calibration& calibration,
                                             const PatientTwin& twin, const Rigid3& init_cam_from_twin,
                                             const cv::Mat& roi, const StereoRegistrationOptions& options,
                                             cv::Mat* mask_out, int* mask_pixels_out) {
  if (!options.Check()) return Status::Error("invalid stereo registration options");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  cv::Mat mask;
  if (!roi.empty()) {
    mask = roi;
  } else {
    if (Status s = calibration.left.Validate(); !s.ok()) return s.WithContext("left camera");
    mask = TwinRegionMask(calibration.left, twin, init_cam_from_twin, options.mask_dilate_px,
                          RegisteredStructures(twin, options.structures));
  }
  const int mask_pixels = mask.type() == CV_8UC1 ? cv::countNonZero(mask) : 0;
  if (mask_out) *mask_out = mask;
  if (mask_pixels_out) *mask_pixels_out = mask_pixels;
  if (mask.type() == CV_8UC1 && mask_pixels == 0)
    return Status::Error(roi.empty() ? "the twin is not in view at the initial pose (empty projected region)"
                                     : "the region of interest is empty");

  StereoCloudOptions cloud_options = options.cloud;
  if (cloud_options.match.num_disparities == 0) {
    // The twin's depth span at the initial pose, from the surface samples ICP registers to.
    std::vector<Eigen::Vector3d> target, target_normals;
    if (Status s = SampleTwinSurface(twin, options.structures, options.twin_samples, &target, &target_normals);
        !s.ok())
      return s;
    double z_near = 1e300, z_far = 0;
    for (size_t i = 0; i < target.size(); i += 16) {
      const double z = (init_cam_from_twin * target[i]).z();
      z_near = std::min(z_near, z);
      z_far = std::max(z_far, z);
    }
    if (!(z_far > 0)) return Status::Error("the twin is behind the camera at the initial pose");
    z_near = std::max(cloud_options.min_depth_mm, z_near / options.depth_margin);
    z_far = std::min(cloud_options.max_depth_mm, z_far * options.depth_margin);
    if (!(z_far > z_near)) return Status::Error("the twin is outside the depth range at the initial pose");
    if (Status s = LimitToDepthSpan(calibration, z_near, z_far, &cloud_options); !s.ok()) return s;
  }
  auto cloud = ComputeStereoCloud(left, right, calibration, mask, cloud_options);
  if (!cloud.ok()) return cloud.status();
  if (static_cast<int>(cloud->points.size()) < options.min_points)
    return Status::Error("only " + std::to_string(cloud->points.size()) +
                         " points were reconstructed in the region (at least " + std::to_string(options.min_points) +
                         " needed): too little texture, a wrong calibration or the twin out of view");
  return cloud;
}

StatusOr<CloudRegistrationResult> RegisterCloudToTwin(const std::vector<Eigen::Vector3d>& points_in_cam,
                                                      const PatientTwin& twin, const Rigid3& init_cam_from_twin,
                                                      const StereoRegistrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.Check()) return Status::Error("invalid stereo registration options");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  if (static_cast<int>(points_in_cam.size()) < options.min_points)
    return Status::Error("the cloud has " + std::to_string(points_in_cam.size()) + " points (at least " +
                         std::to_string(options.min_points) + " needed)");
  std::vector<Eigen::Vector3d> target, target_normals;
  if (Status s = SampleTwinSurface(twin, options.structures, options.twin_samples, &target, &target_normals); !s.ok())
    return s;
  CloudRegistrationResult result;
  const Rigid3 init_twin_from_cam = init_cam_from_twin.Inverse();
  BoundingBox bounds;
  for (const auto& p : target) bounds.Extend(p);
  result.icp_voxel_mm = options.icp_voxel_mm > 0 ? options.icp_voxel_mm : std::max(1e-3, bounds.Diagonal() / 60.0);
  const std::vector<Eigen::Vector3d> source = VoxelDownsample(points_in_cam, result.icp_voxel_mm).points;
  result.icp_points = static_cast<int>(source.size());
  {
    const Point3Tree tree(target);
    const SurfaceFit before = FitToSurface(source, tree, init_twin_from_cam, options.icp.max_correspondence_mm);
    result.rmse_before = before.rmse;
    result.fitness_before = before.fitness;
  }
  auto icp = RegisterIcp(source, target, init_twin_from_cam, options.icp, target_normals);
  if (!icp.ok()) return icp.status();
  result.icp = *icp;
  result.cam_from_twin = icp->target_from_source.Inverse();
  result.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

StatusOr<StereoRegistrationResult> RegisterStereo(const cv::Mat& left, const cv::Mat& right,
                                                  const Calibration& calibration, const PatientTwin& twin,
                                                  const Rigid3& init_cam_from_twin, const cv::Mat& roi,
                                                  const StereoRegistrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  StereoRegistrationResult result;
  auto cloud = ComputeTwinStereoCloud(left, right, calibration, twin, init_cam_from_twin, roi, options, &result.mask,
                                      &result.mask_pixels);
  if (!cloud.ok()) return cloud.status();
  result.cloud = std::move(*cloud);
  auto reg = RegisterCloudToTwin(result.cloud.points, twin, init_cam_from_twin, options);
  if (!reg.ok()) return reg.status();
  result.cam_from_twin = reg->cam_from_twin;
  result.icp = reg->icp;
  result.icp_points = reg->icp_points;
  result.icp_voxel_mm = reg->icp_voxel_mm;
  result.rmse_before = reg->rmse_before;
  result.fitness_before = reg->fitness_before;
  result.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace twinlabel
