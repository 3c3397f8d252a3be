#pragma once
// Partial views of a mesh surface for registration tests and benchmarks: the samples whose normal faces a viewing
// direction (about half of a convex surface), moved by a known pose, with Gaussian noise.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"

namespace twinlabel::testing {

// A rotation drawn uniformly on SO(3) (normalised 4D Gaussian) and a translation in [-range, range]^3 (mm).
inline Rigid3 RandomPose(std::mt19937& rng, double range_mm) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-range_mm, range_mm);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return Rigid3(q.normalized(), Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

// Samples of mesh (about `count` over the whole surface, so fewer are kept) facing a viewer looking along
// view_dir (normal . view_dir < -facing_cos), mapped by moved_from_mesh and perturbed by noise_mm per axis.
inline std::vector<Eigen::Vector3d> PartialView(const TriangleMesh& mesh, size_t count, uint32_t seed,
                                                const Eigen::Vector3d& view_dir, const Rigid3& moved_from_mesh,
                                                double noise_mm, double facing_cos = 0.1) {
  std::vector<Eigen::Vector3d> normals;
  const auto pts = mesh.SamplePoints(count, seed, &normals);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> noise(0, noise_mm > 0 ? noise_mm : 1.0);
  std::vector<Eigen::Vector3d> out;
  const Eigen::Vector3d d = view_dir.normalized();
  for (size_t i = 0; i < pts.size(); ++i) {
    if (normals[i].dot(d) > -facing_cos) continue;  // facing away or grazing: not seen
    const Eigen::Vector3d e(noise(rng), noise(rng), noise(rng));
    out.push_back(moved_from_mesh * pts[i] + (noise_mm > 0 ? e : Eigen::Vector3d::Zero()));
  }
  return out;
}

// A unit viewing direction drawn uniformly on the sphere.
inline Eigen::Vector3d RandomDirection(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

// Appends fraction * size points drawn uniformly in the points' bounding box grown by 20 mm (other tissue, tools).
inline void AddClutter(std::vector<Eigen::Vector3d>* pts, double fraction, std::mt19937& rng) {
  if (fraction <= 0 || pts->empty()) return;
  Eigen::Vector3d lo = pts->front(), hi = pts->front();
  for (const auto& p : *pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo.array() -= 20;
  hi.array() += 20;
  std::uniform_real_distribution<double> u(0, 1);
  const size_t n = static_cast<size_t>(fraction * static_cast<double>(pts->size()));
  for (size_t i = 0; i < n; ++i)
    pts->push_back(lo + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo));
}

}  // namespace twinlabel::testing
