#pragma once
// Registration of a twin to a stereo pair: the stereo cloud (tracking/stereo_cloud.h) inside the twin's projected
// region at the current pose (dilated) or a given ROI, then ICP of the cloud onto the twin surface from that pose.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "assets/calibration_io.h"
#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/icp.h"
#include "tracking/stereo_cloud.h"

namespace twinlabel {

struct StereoRegistrationOptions {
  StereoCloudOptions cloud;
  // The twin's silhouette at the initial pose, grown by this many pixels (covers the error of that pose).
  int mask_dilate_px = 12;
  // ICP of the cloud (left camera, mm) onto the twin surface; trimmed and coarse-to-fine by default.
  IcpOptions icp = DefaultIcp();
  // Area-uniform samples of the twin surface used as the ICP target.
  int twin_samples = 30000;
  // Twin structures registered (indices); empty = every visible structure (all that the cameras see).
  std::vector<int> structures;
  // The disparity search covers the twin's depth span at the initial pose times [1 / depth_margin, depth_margin]
  // when cloud.match.num_disparities is 0 (fewer lost columns and mismatches than the whole depth range).
  double depth_margin = 1.5;
  // ICP runs on the cloud downsampled to voxels of this edge (mm); 0 = the registered surface's bounding-box
  // diagonal / 60 (about 2 mm for a kidney, 0.6 mm for a 35 mm CT patch).
  double icp_voxel_mm = 0;
  // Fewer cloud points than this fail (too little surface seen to register).
  int min_points = 200;
  bool Check() const {
    return cloud.Check() && icp.Check() && mask_dilate_px >= 0 && twin_samples >= 100 && min_points >= 3 &&
           depth_margin >= 1.0 && icp_voxel_mm >= 0;
  }
  static IcpOptions DefaultIcp() { return CloudToSurfaceIcpOptions(); }
};

struct StereoRegistrationResult {
  Rigid3 cam_from_twin;          // registered pose
  IcpResult icp;                 // twin_from_cam as target_from_source, with rmse / fitness / iterations
  StereoCloud cloud;             // the cloud reconstructed (left camera frame, mm), before downsampling
  int icp_points = 0;            // cloud points after the ICP voxel downsampling
  double icp_voxel_mm = 0;       // the voxel used
  cv::Mat mask;                  // CV_8U raw-left mask the cloud was taken from
  int mask_pixels = 0;
  double rmse_before = 0;        // inlier RMS distance cloud -> twin at the initial pose (mm), same distance
  double fitness_before = 0;
  double time_ms = 0;            // whole registration, cloud included
};

// ICP of a point cloud (camera frame, mm) onto the twin surface from init_cam_from_twin, as the second half of
// RegisterStereo (the cloud downsampled to options.icp_voxel_mm, then options.icp). Used by the workstation, which
// reconstructs the cloud once and registers it from whatever pose the expert has.
struct CloudRegistrationResult {
  Rigid3 cam_from_twin;          // registered pose
  IcpResult icp;                 // twin_from_cam as target_from_source, with rmse / fitness / iterations
  int icp_points = 0;            // cloud points after the voxel downsampling
  double icp_voxel_mm = 0;
  double rmse_before = 0;        // inlier RMS distance cloud -> twin at the initial pose (mm)
  double fitness_before = 0;
  double time_ms = 0;
};
StatusOr<CloudRegistrationResult> RegisterCloudToTwin(const std::vector<Eigen::Vector3d>& points_in_cam,
                                                      const PatientTwin& twin, const Rigid3& init_cam_from_twin,
                                                      const StereoRegistrationOptions& options = {});

// The first half of RegisterStereo: the cloud of the pair inside the twin's projected region at init (dilated) or
// roi, with the disparity search limited to the twin's depth span. result->mask / mask_pixels are set too.
StatusOr<StereoCloud> ComputeTwinStereoCloud(const cv::Mat& left, const cv::Mat& right, const Calibration& calibration,
                                             const PatientTwin& twin, const Rigid3& init_cam_from_twin,
                                             const cv::Mat& roi, const StereoRegistrationOptions& options,
                                             cv::Mat* mask = nullptr, int* mask_pixels = nullptr);

// The twin's silhouette at cam_from_twin in the raw (distorted) image of `camera`, dilated by dilate_px: CV_8U
// 0/255. Only the given structures (empty: all visible).
cv::Mat TwinRegionMask(const CameraModel& camera, const PatientTwin& twin, const Rigid3& cam_from_twin, int dilate_px,
                       const std::vector<int>& structures = {});

// Registers the twin to the stereo pair from init_cam_from_twin. roi (CV_8U, raw left geometry) replaces the
// projected-twin mask when not empty. Fails on bad inputs, when the twin is not in view at the initial pose, or
// when too few points are reconstructed.
StatusOr<StereoRegistrationResult> RegisterStereo(const cv::Mat& left, const cv::Mat& right,
                                                  const Calibration& calibration, const PatientTwin& twin,
                                                  const Rigid3& init_cam_from_twin, const cv::Mat& roi = {},
                                                  const StereoRegistrationOptions& options = {});

// The twin surface ICP registers to: area-uniform samples (twin frame, mm) and their face normals.
Status SampleTwinSurface(const PatientTwin& twin, const std::vector<int>& structures, int count,
                         std::vector<Eigen::Vector3d>* points, std::vector<Eigen::Vector3d>* normals);

}  // namespace twinlabel
