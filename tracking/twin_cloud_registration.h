#pragma once
// Global registration (no initial pose) of a patient twin onto a one-view point cloud of it in a camera frame (a
// stereo cloud, mm), as the workstation's Global button does it. The cloud is cleaned (its largest connected
// surface: the background seen around the organ's rim lies behind a depth step), the FPFH + RANSAC search of
// tracking/global_registration.h proposes hypotheses, each is refined by trimmed ICP of the cloud onto the twin, and
// they are judged against the side of the twin the camera sees at each pose: a twin point that faces away from the
// camera cannot have produced a stereo point. The result says whether its figures make it trustworthy.
#include <Eigen/Core>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/global_registration.h"
#include "tracking/icp.h"

namespace twinlabel {

struct TwinCloudGlobalOptions {
  // The search; its voxel_mm 0 = 2.5 % of the twin's bounding-box diagonal (the cloud's own extent grows with the
  // clutter in it).
  GlobalRegistrationOptions global;
  int twin_samples = 20000;          // area-uniform samples of the twin surface
  std::vector<int> structures;       // twin structures registered; empty = every visible one
  // Cloud points are kept in the largest cluster linked within this distance (mm); 0 = keep all.
  double cluster_link_mm = 2.0;
  // Hypotheses of the search refined and judged (the search's answer and its next distinct ones).
  int hypotheses = 6;
  // Refinement of each hypothesis: the cloud downsampled to refine_voxel_mm (0 = the twin's diagonal / 60) onto the
  // twin surface, trimmed point-to-plane ICP (as tracking/stereo_registration.h's RegisterCloudToTwin).
  double refine_voxel_mm = 0;
  IcpOptions refine = DefaultRefine();
  // A cloud point supports a pose when it lies within visible_reach_mm of the twin's camera-facing side.
  double visible_reach_mm = 3.0;
  // Trusted: at least this fraction of the cloud supports the pose, and no other distinct hypothesis comes within
  // min_margin of its support (an ambiguous answer of a near-symmetric organ is not trusted).
  double min_visible_fitness = 0.6;
  double min_margin = 0.15;
  bool Check() const;
  static IcpOptions DefaultRefine() { return CloudToSurfaceIcpOptions(); }
};

struct TwinCloudGlobalResult {
  Rigid3 cam_from_twin;
  bool trusted = false;              // see TwinCloudGlobalOptions::min_visible_fitness / min_margin
  double visible_fitness = 0;        // fraction of the kept cloud within reach of the twin's visible side
  double rmse = 0;                   // RMS of those distances (mm)
  double runner_up_fitness = 0;      // the same for the best other distinct hypothesis (0 when none)
  double voxel_mm = 0;               // the search's voxel
  // The cloud's points, its voxels of half the link distance (the cleaning's unit) and those of them kept.
  size_t cloud_points = 0, cloud_voxels = 0, cloud_voxels_kept = 0;
  int hypotheses_judged = 0;
  GlobalRegistrationResult global;   // the search's own figures (target = cloud, source = twin)
  double clean_ms = 0, search_ms = 0, judge_ms = 0, time_ms = 0;
};

// Registers the twin onto cloud_in_cam (camera frame, mm). Fails on too small clouds or when no hypothesis is found;
// a found but doubtful pose is returned with trusted = false.
StatusOr<TwinCloudGlobalResult> RegisterTwinToCloudGlobal(const std::vector<Eigen::Vector3d>& cloud_in_cam,
                                                          const PatientTwin& twin,
                                                          const TwinCloudGlobalOptions& options = {});

// Fraction of the cloud's points within options.visible_reach_mm of the twin's camera-facing side at cam_from_twin
// (the camera at the origin), and their RMS distance (mm) in *rmse when given.
double VisibleFitness(const std::vector<Eigen::Vector3d>& cloud_in_cam, const PatientTwin& twin,
                      const Rigid3& cam_from_twin, const TwinCloudGlobalOptions& options = {},
                      double* rmse = nullptr);

}  // namespace twinlabel
