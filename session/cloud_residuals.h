#pragma once
// The Register tab's residual colour map: how far each point of a frame's stereo cloud lies from the twin surface
// at a pose (the proposed one of the preview, or the working pose). Points on the surface show green, points that
// the pose leaves off it red; background that slipped into the cloud stays red at every pose. ImGui-free (tested).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

// The twin's visible structures as dense surface samples with normals and a KD-tree over them (twin frame, mm);
// made once per twin, it answers every pose.
class TwinSurfaceIndex {
 public:
  static StatusOr<std::shared_ptr<const TwinSurfaceIndex>> Make(const PatientTwin& twin, int samples = 60000);
  // Distance (mm) of a twin-frame point to the surface: to the nearest sample's tangent plane when the point is
  // within two sample spacings of it (the samples' own spacing would otherwise show as a residual), else to the
  // sample itself.
  double Distance(const Eigen::Vector3d& point_in_twin) const;
  double spacing_mm() const { return spacing_mm_; }

 private:
  TwinSurfaceIndex() = default;
  struct Impl;
  std::shared_ptr<const Impl> impl_;
  double spacing_mm_ = 0;
};

struct CloudResidualMap {
  Rigid3 cam_from_twin;             // the pose the distances were measured at
  std::vector<float> distance_mm;   // per cloud point, in the cloud's order
  double median_mm = 0, p90_mm = 0;
  double within_fraction = 0;       // share of the points within `within_mm` of the surface
  double within_mm = 0;
};

// Distances of camera-frame points (mm) to the twin surface placed by cam_from_twin.
CloudResidualMap ComputeCloudResiduals(const std::vector<Eigen::Vector3d>& points_in_cam, const TwinSurfaceIndex& twin,
                                       const Rigid3& cam_from_twin, double within_mm = 2.0);

}  // namespace twinlabel
