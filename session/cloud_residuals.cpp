#include "session/cloud_residuals.h"

#include <algorithm>
#include <cmath>

#include "tracking/point_kdtree.h"
#include "tracking/stereo_registration.h"

namespace twinlabel {

struct TwinSurfaceIndex::Impl {
  std::vector<Eigen::Vector3d> points, normals;
  std::unique_ptr<Point3Tree> tree;
};

StatusOr<std::shared_ptr<const TwinSurfaceIndex>> TwinSurfaceIndex::Make(const PatientTwin& twin, int samples) {
  auto impl = std::make_shared<Impl>();
  if (Status s = SampleTwinSurface(twin, {}, std::max(samples, 100), &impl->points, &impl->normals); !s.ok()) return s;
  impl->tree = std::make_unique<Point3Tree>(impl->points);
  double area = 0;
  for (const TwinStructure& st : twin.structures)
    if (st.visible) area += st.mesh.SurfaceArea();
  std::shared_ptr<TwinSurfaceIndex> index(new TwinSurfaceIndex());
  index->spacing_mm_ = std::sqrt(area / static_cast<double>(impl->points.size()));
  index->impl_ = std::move(impl);
  return std::shared_ptr<const TwinSurfaceIndex>(std::move(index));
}

double TwinSurfaceIndex::Distance(const Eigen::Vector3d& p) const {
  uint32_t i = 0;
  double d2 = 0;
  if (!impl_->tree->Nearest(p.data(), &i, &d2)) return std::numeric_limits<double>::infinity();
  const double d = std::sqrt(d2);
  if (d > 2 * spacing_mm_) return d;
  return std::abs((p - impl_->points[i]).dot(impl_->normals[i]));
}

CloudResidualMap ComputeCloudResiduals(const std::vector<Eigen::Vector3d>& points_in_cam, const TwinSurfaceIndex& twin,
                                       const Rigid3& cam_from_twin, double within_mm) {
  CloudResidualMap map;
  map.cam_from_twin = cam_from_twin;
  map.within_mm = within_mm;
  const Rigid3 twin_from_cam = cam_from_twin.Inverse();
  map.distance_mm.reserve(points_in_cam.size());
  size_t within = 0;
  for (const Eigen::Vector3d& p : points_in_cam) {
    const double d = twin.Distance(twin_from_cam * p);
    map.distance_mm.push_back(static_cast<float>(d));
    if (d <= within_mm) ++within;
  }
  if (points_in_cam.empty()) return map;
  std::vector<float> sorted = map.distance_mm;
  auto quantile = [&sorted](double q) {
    const size_t k = std::min(sorted.size() - 1, static_cast<size_t>(q * static_cast<double>(sorted.size())));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(k), sorted.end());
    return static_cast<double>(sorted[k]);
  };
  map.median_mm = quantile(0.5);
  map.p90_mm = quantile(0.9);
  map.within_fraction = static_cast<double>(within) / static_cast<double>(points_in_cam.size());
  return map;
}

}  // namespace twinlabel
