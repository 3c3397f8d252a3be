#pragma once
// Rigid ICP between two point sets (mm): point-to-point, point-to-plane and symmetric objectives, a KD-tree on
// the target (nanoflann), trimming of the worst correspondences, a coarse-to-fine distance schedule and the quality
// figures of Open3D's RegistrationResult (fitness, inlier RMSE, iterations).
#include <Eigen/Core>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

enum class IcpMethod { kPointToPoint, kPointToPlane, kSymmetric };

struct IcpOptions {
  IcpMethod method = IcpMethod::kPointToPlane;
  double max_correspondence_mm = 10.0;  // pairs farther apart are ignored
  int max_iterations = 50;
  // Stop when the pose update is below both (rad, mm).
  double min_rotation_step = 1e-6;
  double min_translation_step = 1e-5;
  // Keep this fraction of the closest pairs in each iteration (1 = no trimming).
  double trim_fraction = 1.0;
  // Coarse-to-fine: run first with max_correspondence_mm * 4, * 2 (when true), then at the final distance.
  bool multi_scale = false;
  // Threads of the correspondence search: 0 = a shared pool of all cores, 1 = the calling thread only. Small clouds
  // always run on the calling thread. The result does not depend on the thread count (fixed chunks, summed in order).
  int threads = 0;
  bool Check() const {
    return max_correspondence_mm > 0 && max_iterations > 0 && trim_fraction > 0 && trim_fraction <= 1 &&
           min_rotation_step >= 0 && min_translation_step >= 0 && threads >= 0;
  }
};

// The ICP that registers a one-view cloud (stereo, camera frame) onto a twin surface: point-to-plane within 4 mm,
// at most 60 iterations per scale, the worst 20 % of the pairs trimmed (background, stereo mismatches), coarse to
// fine. Shared by the stereo registration and the refinement of global hypotheses.
inline IcpOptions CloudToSurfaceIcpOptions() {
  IcpOptions o;
  o.method = IcpMethod::kPointToPlane;
  o.max_correspondence_mm = 4.0;
  o.max_iterations = 60;
  o.trim_fraction = 0.8;
  o.multi_scale = true;
  return o;
}

struct IcpResult {
  Rigid3 target_from_source;
  double rmse = 0;          // RMS distance of the inlier pairs at the final pose (mm)
  double fitness = 0;       // inlier pairs / source points
  int iterations = 0;
  bool converged = false;
};

// Surface normals of a point cloud from its k nearest neighbours (PCA), oriented away from the centroid.
std::vector<Eigen::Vector3d> EstimateNormals(const std::vector<Eigen::Vector3d>& points, int k = 16);

// Registers source onto target starting from `init`. target_normals are needed for point-to-plane and symmetric
// (computed with EstimateNormals when empty); source_normals for symmetric (likewise).
StatusOr<IcpResult> RegisterIcp(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                const Rigid3& init, const IcpOptions& options,
                                std::vector<Eigen::Vector3d> target_normals = {},
                                std::vector<Eigen::Vector3d> source_normals = {});

}  // namespace twinlabel
