#include "tracking/registration_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twinlabel {

PointErrors SummariseErrors(std::vector<double> distances) {
  PointErrors e;
  e.per_point = std::move(distances);
  if (e.per_point.empty()) return e;
  double sum = 0, sum2 = 0;
  for (double d : e.per_point) sum += d, sum2 += d * d, e.max = std::max(e.max, d);
  const double n = static_cast<double>(e.per_point.size());
  e.mean = sum / n;
  e.rms = std::sqrt(sum2 / n);
  return e;
}

double FiducialRegistrationError(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                 const Rigid3& target_from_source) {
  if (source.size() != target.size()) throw std::invalid_argument("FiducialRegistrationError: size mismatch");
  std::vector<double> d;
  d.reserve(source.size());
  for (size_t i = 0; i < source.size(); ++i) d.push_back((target_from_source * source[i] - target[i]).norm());
  return SummariseErrors(std::move(d)).rms;
}

PointErrors TargetRegistrationError(const std::vector<Eigen::Vector3d>& points_in_source,
                                    const Rigid3& estimate_target_from_source,
                                    const Rigid3& reference_target_from_source) {
  std::vector<double> d;
  d.reserve(points_in_source.size());
  for (const auto& p : points_in_source)
    d.push_back((estimate_target_from_source * p - reference_target_from_source * p).norm());
  return SummariseErrors(std::move(d));
}

double MeanVertexError(const TriangleMesh& mesh, const Rigid3& a, const Rigid3& b) {
  std::vector<double> d;
  d.reserve(mesh.positions.size());
  for (const auto& v : mesh.positions) {
    const Eigen::Vector3d p = v.cast<double>();
    d.push_back((a * p - b * p).norm());
  }
  return SummariseErrors(std::move(d)).mean;
}

SurfaceFit FitToSurface(const std::vector<Eigen::Vector3d>& points, const Point3Tree& surface,
                        const Rigid3& surface_from_points, double max_mm) {
  SurfaceFit fit;
  double sum = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = surface_from_points * p;
    uint32_t index = 0;
    double d2 = 0;
    if (surface.Nearest(q.data(), &index, &d2) && d2 <= max_mm * max_mm) {
      sum += d2;
      ++fit.inliers;
    }
  }
  fit.rmse = fit.inliers ? std::sqrt(sum / static_cast<double>(fit.inliers)) : 0.0;
  fit.fitness = points.empty() ? 0.0 : static_cast<double>(fit.inliers) / static_cast<double>(points.size());
  return fit;
}

}  // namespace twinlabel
