#include "tracking/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <limits>
#include <memory>
#include <nanoflann.hpp>

namespace twinlabel {
namespace {

struct CloudAdaptor {
  const std::vector<Eigen::Vector3d>& pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return pts[i][static_cast<int>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const { return false; }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>, CloudAdaptor, 3>;

struct Pair {
  size_t s;
  uint32_t t;
  double d2;
};

// Best rigid transform minimising sum |R p + t - q|^2 (Kabsch/Umeyama without scale).
Rigid3 SolvePointToPoint(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                         const std::vector<Pair>& pairs) {
  Eigen::Vector3d mp = Eigen::Vector3d::Zero(), mq = Eigen::Vector3d::Zero();
  for (const Pair& p : pairs) mp += src[p.s], mq += dst[p.t];
  mp /= pairs.size();
  mq /= pairs.size();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const Pair& p : pairs) H += (src[p.s] - mp) * (dst[p.t] - mq).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  return Rigid3(R, mq - R * mp);
}

// Linearised point-to-plane (or symmetric, with summed normals) step: minimise sum ((R p + t - q) . n)^2.
Rigid3 SolvePlane(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  const std::vector<Eigen::Vector3d>& n_dst, const std::vector<Eigen::Vector3d>* n_src,
                  const std::vector<Pair>& pairs) {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (const Pair& pr : pairs) {
    const Eigen::Vector3d& p = src[pr.s];
    const Eigen::Vector3d& q = dst[pr.t];
    Eigen::Vector3d n = n_dst[pr.t];
    if (n_src) {
      const Eigen::Vector3d ns = (*n_src)[pr.s];
      n = n.dot(ns) >= 0 ? Eigen::Vector3d(n + ns) : Eigen::Vector3d(n - ns);
      if (n.norm() < 1e-9) continue;
      n.normalize();
    }
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = p.cross(n);
    J.tail<3>() = n;
    const double r = (p - q).dot(n);
    A += J * J.transpose();
    b -= J * r;
  }
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d R =
      angle > 1e-12 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  return Rigid3(R, x.tail<3>());
}

}  // namespace

std::vector<Eigen::Vector3d> EstimateNormals(const std::vector<Eigen::Vector3d>& points, int k) {
  std::vector<Eigen::Vector3d> normals(points.size(), Eigen::Vector3d::UnitZ());
  if (points.size() < 3) return normals;
  CloudAdaptor adaptor{points};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= points.size();
  const size_t kk = std::min<size_t>(static_cast<size_t>(std::max(k, 3)), points.size());
  std::vector<uint32_t> idx(kk);  // nanoflann 1.4 indexes with uint32_t
  std::vector<double> d2(kk);
  for (size_t i = 0; i < points.size(); ++i) {
    const size_t found = tree.knnSearch(points[i].data(), kk, idx.data(), d2.data());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t j = 0; j < found; ++j) mean += points[idx[j]];
    mean /= static_cast<double>(found);
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < found; ++j) C += (points[idx[j]] - mean) * (points[idx[j]] - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Eigen::Vector3d n = es.eigenvectors().col(0);
    if (n.dot(points[i] - centroid) < 0) n = -n;
    normals[i] = n;
  }
  return normals;
}

StatusOr<IcpResult> RegisterIcp(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                const Rigid3& init, const IcpOptions& options,
                                std::vector<Eigen::Vector3d> target_normals,
                                std::vector<Eigen::Vector3d> source_normals) {
  if (!options.Check()) return Status::Error("ICP options: distances, iterations and trim fraction must be positive");
  if (source.size() < 3 || target.size() < 3) return Status::Error("ICP needs at least 3 points in each cloud");
  const bool planar = options.method != IcpMethod::kPointToPoint;
  if (planar && target_normals.empty()) target_normals = EstimateNormals(target);
  if (options.method == IcpMethod::kSymmetric && source_normals.empty()) source_normals = EstimateNormals(source);
  if (planar && target_normals.size() != target.size()) return Status::Error("one normal per target point needed");
  CloudAdaptor adaptor{target};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();

  std::vector<double> schedule;
  if (options.multi_scale) schedule = {4 * options.max_correspondence_mm, 2 * options.max_correspondence_mm};
  schedule.push_back(options.max_correspondence_mm);

  IcpResult result;
  result.target_from_source = init;
  std::vector<Eigen::Vector3d> moved(source.size()), moved_normals;
  std::vector<Pair> pairs;
  // Each point's nearest target from the previous iteration bounds this iteration's search (the result stays the
  // exact nearest neighbour; the tree only visits cells closer than the bound).
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> last_nearest(source.size(), kNone);
  auto correspond = [&](double max_d) {
    const Eigen::Matrix3d R = result.target_from_source.RotationMatrix();
    const Eigen::Vector3d t = result.target_from_source.translation;
    const double max_d2 = max_d * max_d;
    pairs.clear();
    for (size_t i = 0; i < source.size(); ++i) {
      moved[i] = R * source[i] + t;
      double bound = max_d2;
      uint32_t best = kNone;
      if (last_nearest[i] != kNone) {
        const double d2_last = (moved[i] - target[last_nearest[i]]).squaredNorm();
        if (d2_last <= bound) bound = d2_last, best = last_nearest[i];
      }
      uint32_t j = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double, uint32_t> found(1);
      found.init(&j, &d2);
      d2 = bound;  // the search only accepts points closer than this
      tree.findNeighbors(found, moved[i].data(), nanoflann::SearchParams());
      if (found.size() == 1) best = j, bound = d2;
      if (best == kNone) continue;
      last_nearest[i] = best;
      pairs.push_back({i, best, bound});
    }
    if (options.trim_fraction < 1.0 && pairs.size() > 10) {
      const size_t keep = std::max<size_t>(3, static_cast<size_t>(pairs.size() * options.trim_fraction));
      std::nth_element(pairs.begin(), pairs.begin() + static_cast<long>(keep) - 1, pairs.end(),
                       [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
      pairs.resize(keep);
    }
    if (options.method == IcpMethod::kSymmetric) {
      moved_normals.resize(source.size());
      for (size_t i = 0; i < source.size(); ++i) moved_normals[i] = R * source_normals[i];
    }
  };
  for (size_t level = 0; level < schedule.size(); ++level) {
    for (int it = 0; it < options.max_iterations; ++it) {
      correspond(schedule[level]);
      if (pairs.size() < 6) return Status::Error("ICP found fewer than 6 correspondences: the initial pose is too far off");
      const Rigid3 step = options.method == IcpMethod::kPointToPoint
                              ? SolvePointToPoint(moved, target, pairs)
                              : SolvePlane(moved, target, target_normals,
                                           options.method == IcpMethod::kSymmetric ? &moved_normals : nullptr, pairs);
      if (!step.IsValid()) return Status::Error("ICP step is degenerate (all points on a line or plane?)");
      result.target_from_source = step * result.target_from_source;
      ++result.iterations;
      const double rot = RotationDistance(step, Rigid3::Identity()), trans = step.translation.norm();
      if (rot < options.min_rotation_step && trans < options.min_translation_step) {
        if (level + 1 == schedule.size()) result.converged = true;
        break;
      }
    }
  }
  correspond(options.max_correspondence_mm);
  double sum = 0;
  for (const Pair& p : pairs) sum += p.d2;
  result.rmse = pairs.empty() ? 0.0 : std::sqrt(sum / pairs.size());
  result.fitness = static_cast<double>(pairs.size()) / source.size();
  return result;
}

}  // namespace twinlabel
