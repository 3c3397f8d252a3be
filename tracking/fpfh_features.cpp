#include "tracking/fpfh_features.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tracking/point_kdtree.h"

namespace twinlabel {
namespace {

constexpr int kBins = 11;

int Bin(double value, double lo, double hi) {
  const int b = static_cast<int>(std::floor((value - lo) / (hi - lo) * kBins));
  return std::clamp(b, 0, kBins - 1);
}

using Spfh = std::array<float, 3 * kBins>;

}  // namespace

Eigen::Vector3d PairFeature(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                            const Eigen::Vector3d& n2) {
  Eigen::Vector3d d = p2 - p1;
  const double len = d.norm();
  if (len <= 0) return Eigen::Vector3d::Zero();
  d /= len;
  // The source of the frame is the point whose normal makes the smaller angle with the line between them.
  Eigen::Vector3d ps_n = n1, pt_n = n2, line = d;
  if (n1.dot(d) < -n2.dot(d)) {  // angle(n1, d) > angle(n2, -d), without the arc cosines
    ps_n = n2;
    pt_n = n1;
    line = -d;
  }
  const Eigen::Vector3d u = ps_n;
  Eigen::Vector3d v = line.cross(u);
  const double vn = v.norm();
  if (vn < 1e-12) return Eigen::Vector3d(0, u.dot(line), 0);
  v /= vn;
  const Eigen::Vector3d w = u.cross(v);
  return Eigen::Vector3d(v.dot(pt_n), u.dot(line), std::atan2(w.dot(pt_n), u.dot(pt_n)));
}

bool IsValidFeature(const FpfhFeature& f) {
  return std::any_of(f.begin(), f.end(), [](float x) { return x != 0.f; });
}

std::vector<FpfhFeature> ComputeFpfh(const std::vector<Eigen::Vector3d>& points,
                                     const std::vector<Eigen::Vector3d>& normals, const FpfhOptions& options) {
  if (!options.Check()) throw std::invalid_argument("ComputeFpfh: invalid options");
  if (normals.size() != points.size()) throw std::invalid_argument("ComputeFpfh: one normal per point needed");
  const size_t n = points.size();
  std::vector<FpfhFeature> out(n, FpfhFeature{});
  if (n == 0) return out;
  const Point3Tree tree(points);
  const double r2 = options.radius_mm * options.radius_mm;
  std::vector<std::vector<std::pair<uint32_t, double>>> neighbours(n);
  std::vector<Spfh> spfh(n, Spfh{});
  for (size_t i = 0; i < n; ++i) {
    auto& nb = neighbours[i];
    tree.Radius(points[i].data(), r2, &nb);
    nb.erase(std::remove_if(nb.begin(), nb.end(), [&](const auto& e) { return e.first == i || e.second <= 0; }),
             nb.end());
    std::sort(nb.begin(), nb.end());  // index order: independent of the tree's traversal
    if (static_cast<int>(nb.size()) < options.min_neighbours) continue;
    Spfh& h = spfh[i];
    const float unit = 100.f / static_cast<float>(nb.size());
    for (const auto& [j, d2] : nb) {
      const Eigen::Vector3d f = PairFeature(points[i], normals[i], points[j], normals[j]);
      h[static_cast<size_t>(Bin(f.x(), -1, 1))] += unit;
      h[static_cast<size_t>(kBins + Bin(f.y(), -1, 1))] += unit;
      h[static_cast<size_t>(2 * kBins + Bin(f.z(), -M_PI, M_PI))] += unit;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const auto& nb = neighbours[i];
    if (static_cast<int>(nb.size()) < options.min_neighbours) continue;
    // Own histogram plus the distance-weighted mean of the neighbours' (closer neighbours count more).
    std::array<double, 3 * kBins> acc{};
    double wsum = 0;
    for (const auto& [j, d2] : nb) {
      if (static_cast<int>(neighbours[j].size()) < options.min_neighbours) continue;
      const double w = options.radius_mm / std::sqrt(d2);
      for (size_t b = 0; b < acc.size(); ++b) acc[b] += w * spfh[j][b];
      wsum += w;
    }
    FpfhFeature& f = out[i];
    for (size_t b = 0; b < acc.size(); ++b)
      f[b] = spfh[i][b] + static_cast<float>(wsum > 0 ? acc[b] / wsum : 0.0);
    // Each of the three histograms sums to 100 again.
    for (int part = 0; part < 3; ++part) {
      float s = 0;
      for (int b = 0; b < kBins; ++b) s += f[static_cast<size_t>(part * kBins + b)];
      if (s > 0)
        for (int b = 0; b < kBins; ++b) f[static_cast<size_t>(part * kBins + b)] *= 100.f / s;
    }
  }
  return out;
}

}  // namespace twinlabel
