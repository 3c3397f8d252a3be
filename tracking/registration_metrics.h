#pragma once
// Error figures of a registration (mm): fiducial registration error over the pairs used to register, target
// registration error over other points given an estimate and a reference pose, and mean mesh-vertex error.
#include <Eigen/Core>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"
#include "tracking/point_kdtree.h"

namespace twinlabel {

// Summary of per-point distances (mm).
struct PointErrors {
  std::vector<double> per_point;
  double mean = 0;
  double rms = 0;
  double max = 0;
};

// Summarises distances; all zero for an empty list.
PointErrors SummariseErrors(std::vector<double> distances);

// FRE: RMS of |target_from_source * source_i - target_i| (mm). Source and target must have equal sizes (throws).
double FiducialRegistrationError(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                 const Rigid3& target_from_source);

// TRE: for each point of the source frame, the distance between where the estimate and where the reference
// (ground truth) put it in the target frame (mm).
PointErrors TargetRegistrationError(const std::vector<Eigen::Vector3d>& points_in_source,
                                    const Rigid3& estimate_target_from_source, const Rigid3& reference_target_from_source);

// How well a point set fits a surface at a pose, as ICP defines it: the pairs whose nearest surface point is within
// max_mm are inliers; rmse is over them (mm), fitness is their fraction of all points (0 for no points).
struct SurfaceFit {
  double rmse = 0;
  double fitness = 0;
  size_t inliers = 0;
};
SurfaceFit FitToSurface(const std::vector<Eigen::Vector3d>& points, const Point3Tree& surface,
                        const Rigid3& surface_from_points, double max_mm);

// Mean distance (mm) between the mesh's vertices placed by pose a and by pose b (the mean-vertex / ADD error).
double MeanVertexError(const TriangleMesh& mesh, const Rigid3& a, const Rigid3& b);

}  // namespace twinlabel
