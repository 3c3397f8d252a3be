#include "tracking/global_registration.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <random>

#include "core/mesh.h"
#include "tracking/fpfh_features.h"
#include "tracking/icp.h"
#include "tracking/landmark_registration.h"
#include "tracking/outlier_filter.h"
#include "tracking/point_kdtree.h"
#include "tracking/registration_metrics.h"
#include "tracking/voxel_downsample.h"

namespace twinlabel {
namespace {

using Clock = std::chrono::steady_clock;
using FeatureTree = PointKdTree<FpfhFeature, float, 33>;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double Diagonal(const std::vector<Eigen::Vector3d>& pts) {
  BoundingBox box;
  for (const auto& p : pts) box.Extend(p);
  return box.Diagonal();
}

struct Match {
  uint32_t s, t;
  bool operator<(const Match& o) const { return s != o.s ? s < o.s : t < o.t; }
  bool operator==(const Match& o) const { return s == o.s && t == o.t; }
};

// Nearest neighbour in feature space from every valid source feature to the target, and back; the union.
std::vector<Match> MatchFeatures(const std::vector<FpfhFeature>& fs, const std::vector<FpfhFeature>& ft) {
  std::vector<uint32_t> valid_s, valid_t;
  std::vector<FpfhFeature> vs, vt;
  for (uint32_t i = 0; i < fs.size(); ++i)
    if (IsValidFeature(fs[i])) valid_s.push_back(i), vs.push_back(fs[i]);
  for (uint32_t j = 0; j < ft.size(); ++j)
    if (IsValidFeature(ft[j])) valid_t.push_back(j), vt.push_back(ft[j]);
  std::vector<Match> matches;
  if (vs.empty() || vt.empty()) return matches;
  const FeatureTree tree_t(vt), tree_s(vs);
  uint32_t k = 0;
  float d2 = 0;
  for (size_t i = 0; i < vs.size(); ++i)
    if (tree_t.Nearest(vs[i].data(), &k, &d2)) matches.push_back({valid_s[i], valid_t[k]});
  for (size_t j = 0; j < vt.size(); ++j)
    if (tree_s.Nearest(vt[j].data(), &k, &d2)) matches.push_back({valid_s[k], valid_t[j]});
  std::sort(matches.begin(), matches.end());
  matches.erase(std::unique(matches.begin(), matches.end()), matches.end());
  return matches;
}

struct Hypothesis {
  Rigid3 pose;
  size_t inliers = 0;
};

// Keeps the best `capacity` hypotheses that differ by more than a few degrees or voxels from each other.
class TopHypotheses {
 public:
  TopHypotheses(size_t capacity, double near_mm) : capacity_(capacity), near_mm_(near_mm) {}
  size_t WorstKept() const { return list_.size() < capacity_ ? 0 : list_.back().inliers; }
  void Offer(const Hypothesis& h) {
    for (auto& kept : list_) {
      if (RotationDistance(kept.pose, h.pose) < 10 * M_PI / 180 && TranslationDistance(kept.pose, h.pose) < near_mm_) {
        if (h.inliers > kept.inliers) kept = h;
        Sort();
        return;
      }
    }
    if (list_.size() == capacity_ && h.inliers <= list_.back().inliers) return;
    list_.push_back(h);
    Sort();
    if (list_.size() > capacity_) list_.pop_back();
  }
  const std::vector<Hypothesis>& list() const { return list_; }

 private:
  void Sort() {
    std::stable_sort(list_.begin(), list_.end(),
                     [](const Hypothesis& a, const Hypothesis& b) { return a.inliers > b.inliers; });
  }
  size_t capacity_;
  double near_mm_;
  std::vector<Hypothesis> list_;
};

size_t CountInliers(const Rigid3& pose, const std::vector<Match>& matches, const std::vector<Eigen::Vector3d>& src,
                    const std::vector<Eigen::Vector3d>& dst, double thr2, std::vector<uint32_t>* which = nullptr) {
  const Eigen::Matrix3d R = pose.RotationMatrix();
  const Eigen::Vector3d& t = pose.translation;
  size_t n = 0;
  for (uint32_t m = 0; m < matches.size(); ++m) {
    if ((R * src[matches[m].s] + t - dst[matches[m].t]).squaredNorm() <= thr2) {
      ++n;
      if (which) which->push_back(m);
    }
  }
  return n;
}

bool EdgesAgree(const std::array<Eigen::Vector3d, 3>& a, const std::array<Eigen::Vector3d, 3>& b, double ratio,
                double min_edge) {
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const double la = (a[i] - a[j]).norm(), lb = (b[i] - b[j]).norm();
    if (std::min(la, lb) < min_edge || std::min(la, lb) < ratio * std::max(la, lb)) return false;
  }
  // Reject slivers: a nearly collinear triple does not fix the rotation about its line.
  return (a[1] - a[0]).cross(a[2] - a[0]).norm() > min_edge * min_edge;
}

// Mean truncated-quadratic agreement of the source points with the target at a pose, in [0, 1].
double Agreement(const Rigid3& pose, const std::vector<Eigen::Vector3d>& src, const Point3Tree& tree, double thr2) {
  double score = 0;
  const Eigen::Matrix3d R = pose.RotationMatrix();
  for (const auto& p : src) {
    const Eigen::Vector3d q = R * p + pose.translation;
    uint32_t j = 0;
    double d2 = 0;
    if (tree.Nearest(q.data(), &j, &d2) && d2 < thr2) score += 1.0 - d2 / thr2;
  }
  return src.empty() ? 0.0 : score / static_cast<double>(src.size());
}

// Mean truncated-quadratic point-to-plane agreement of the source points with the target at a pose, in [0, 1].
double PlaneAgreement(const Rigid3& pose, const std::vector<Eigen::Vector3d>& src,
                      const std::vector<Eigen::Vector3d>& dst, const std::vector<Eigen::Vector3d>& dst_normals,
                      const Point3Tree& tree, double thr2) {
  double score = 0;
  const Eigen::Matrix3d R = pose.RotationMatrix();
  for (const auto& p : src) {
    const Eigen::Vector3d q = R * p + pose.translation;
    uint32_t j = 0;
    double d2 = 0;
    if (!tree.Nearest(q.data(), &j, &d2) || d2 > 16 * thr2) continue;
    const double e = (q - dst[j]).dot(dst_normals[j]);
    if (e * e < thr2) score += 1.0 - e * e / thr2;
  }
  return src.empty() ? 0.0 : score / static_cast<double>(src.size());
}

// Rotations by 180 degrees about each principal axis of the points, through their centroid.
std::vector<Rigid3> PrincipalTurns(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  std::vector<Rigid3> turns;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, es.eigenvectors().col(k).normalized()).toRotationMatrix();
    turns.emplace_back(R, c - R * c);
  }
  return turns;
}


void SetFit(GlobalRegistrationResult& result, const SurfaceFit& fit) {
  result.rmse = fit.rmse;
  result.fitness = fit.fitness;
}

struct Verified {
  Rigid3 pose;
  double score = 0;
};

}  // namespace

bool GlobalRegistrationOptions::Check() const {
  return voxel_mm >= 0 && outlier_radius_voxels > 0 && normal_neighbours >= 3 && feature_radius_voxels > 0 &&
         ransac_max_iterations > 0 &&
         ransac_min_iterations >= 0 && ransac_confidence >= 0 && ransac_confidence < 1 && edge_length_ratio > 0 &&
         edge_length_ratio < 1 && inlier_voxels > 0 && candidates >= 1 && finalists >= 1 &&
         finalist_score_ratio >= 0 && finalist_score_ratio <= 1 && refine_voxels > 0 && refine_iterations > 0;
}

StatusOr<GlobalRegistrationResult> RegisterGlobal(const std::vector<Eigen::Vector3d>& source,
                                                  const std::vector<Eigen::Vector3d>& target,
                                                  const GlobalRegistrationOptions& options,
                                                  const std::vector<Eigen::Vector3d>& target_normals) {
  if (!options.Check()) return Status::Error("global registration options out of range");
  if (source.size() < 10 || target.size() < 10)
    return Status::Error("global registration needs at least 10 points in each cloud");
  if (!target_normals.empty() && target_normals.size() != target.size())
    return Status::Error("one normal per target point needed");
  const auto t_start = Clock::now();
  GlobalRegistrationResult result;
  result.voxel_mm = options.voxel_mm > 0 ? options.voxel_mm : 0.025 * std::max(Diagonal(source), Diagonal(target));
  if (!(result.voxel_mm > 0) || !std::isfinite(result.voxel_mm))
    return Status::Error("global registration: the clouds have no extent (all points coincide?)");
  const double voxel = result.voxel_mm;

  auto t0 = Clock::now();
  // Voxels hold one point each whatever their count, so scattered outliers outweigh the surface after
  // downsampling; drop the isolated ones.
  const double sparse_radius = options.outlier_radius_voxels * voxel;
  const std::vector<Eigen::Vector3d> src =
      RemoveSparsePoints(VoxelDownsample(source, voxel).points, sparse_radius, options.outlier_min_neighbours);
  const std::vector<Eigen::Vector3d> dst =
      RemoveSparsePoints(VoxelDownsample(target, voxel).points, sparse_radius, options.outlier_min_neighbours);
  result.source_samples = src.size();
  result.target_samples = dst.size();
  result.timing.downsample_ms = MsSince(t0);
  if (src.size() < 10 || dst.size() < 10)
    return Status::Error("global registration: fewer than 10 points left after downsampling at " +
                         std::to_string(voxel) + " mm; use a smaller --voxel");
  if (options.register_smaller_onto_larger && src.size() > 1.25 * dst.size()) {
    // The source covers more surface than the target (a model onto a partial view): solve the other way round,
    // where the scores measure how much of the smaller cloud lies on the larger, then invert.
    GlobalRegistrationOptions inverse_options = options;
    inverse_options.voxel_mm = voxel;
    inverse_options.register_smaller_onto_larger = false;
    auto inverse = RegisterGlobal(target, source, inverse_options);
    if (!inverse.ok()) return inverse.status();
    result = *inverse;
    result.swapped = true;
    result.target_from_source = inverse->target_from_source.Inverse();
    result.coarse_target_from_source = inverse->coarse_target_from_source.Inverse();
    for (Rigid3& h : result.hypotheses) h = h.Inverse();
    std::swap(result.source_samples, result.target_samples);
    SetFit(result, FitToSurface(source, Point3Tree(target), result.target_from_source, options.refine_voxels * voxel));
    result.timing.total_ms = MsSince(t_start);
    return result;
  }

  t0 = Clock::now();
  const auto n_src = EstimateNormals(src, options.normal_neighbours);
  const auto n_dst = EstimateNormals(dst, options.normal_neighbours);
  FpfhOptions fo;
  fo.radius_mm = options.feature_radius_voxels * voxel;
  const auto f_src = ComputeFpfh(src, n_src, fo);
  const auto f_dst = ComputeFpfh(dst, n_dst, fo);
  result.timing.features_ms = MsSince(t0);

  t0 = Clock::now();
  const std::vector<Match> matches = MatchFeatures(f_src, f_dst);
  result.correspondences = matches.size();
  result.timing.matching_ms = MsSince(t0);
  if (matches.size() < 3)
    return Status::Error("global registration: fewer than 3 feature matches (surfaces too small or too smooth?)");

  t0 = Clock::now();
  const double thr = options.inlier_voxels * voxel, thr2 = thr * thr;
  TopHypotheses top(static_cast<size_t>(options.candidates), 3 * voxel);
  std::mt19937 rng(options.seed);
  const auto m = static_cast<uint32_t>(matches.size());
  size_t best = 0;
  int it = 0;
  for (; it < options.ransac_max_iterations; ++it) {
    if (it >= options.ransac_min_iterations && best > 0 && options.ransac_confidence > 0) {
      const double w = static_cast<double>(best) / m;
      const double needed = std::log(1 - options.ransac_confidence) / std::log(std::max(1e-12, 1 - w * w * w));
      if (it >= needed) break;
    }
    std::array<uint32_t, 3> pick{};
    for (auto& k : pick) k = static_cast<uint32_t>(rng() % m);
    if (pick[0] == pick[1] || pick[0] == pick[2] || pick[1] == pick[2]) continue;
    std::array<Eigen::Vector3d, 3> a, b;
    for (int k = 0; k < 3; ++k) a[k] = src[matches[pick[k]].s], b[k] = dst[matches[pick[k]].t];
    if (!EdgesAgree(a, b, options.edge_length_ratio, 2 * voxel)) continue;
    const Rigid3 pose = FitPointPairs(a, b);
    const size_t inliers = CountInliers(pose, matches, src, dst, thr2);
    if (inliers < 3 || inliers < top.WorstKept()) continue;
    top.Offer({pose, inliers});
    best = std::max(best, inliers);
  }
  result.ransac_iterations = it;
  result.timing.ransac_ms = MsSince(t0);
  if (top.list().empty()) return Status::Error("global registration: RANSAC found no consistent hypothesis");

  // Verify: refit each hypothesis on its agreeing matches, polish it by ICP on the downsampled clouds and score
  // how much of the source then lies on the target.
  t0 = Clock::now();
  const Point3Tree dst_tree(dst);
  IcpOptions vo;
  vo.max_correspondence_mm = thr;
  vo.max_iterations = 20;
  vo.multi_scale = true;
  std::vector<Verified> verified;
  for (const Hypothesis& h : top.list()) {
    std::vector<uint32_t> agree;
    CountInliers(h.pose, matches, src, dst, thr2, &agree);
    Rigid3 pose = h.pose;
    if (agree.size() >= 3) {
      std::vector<Eigen::Vector3d> a, b;
      for (uint32_t k : agree) a.push_back(src[matches[k].s]), b.push_back(dst[matches[k].t]);
      if (PlanarSpread(a) > 1e-3) pose = FitPointPairs(a, b);
    }
    auto icp = RegisterIcp(src, dst, pose, vo, n_dst);
    if (icp.ok()) pose = icp->target_from_source;
    verified.push_back({pose, Agreement(pose, src, dst_tree, thr2)});
  }
  const auto by_score = [](const Verified& x, const Verified& y) { return x.score > y.score; };
  std::stable_sort(verified.begin(), verified.end(), by_score);
  // Organs are ellipsoid-like: the best pose turned by 180 degrees about one of the target's principal axes
  // often fits almost as well, and RANSAC may have found only one of the two. Verify those turns too.
  if (options.try_symmetric_turns) {
    const Verified best_so_far = verified.front();
    for (const Rigid3& turn : PrincipalTurns(dst)) {
      auto icp = RegisterIcp(src, dst, turn * best_so_far.pose, vo, n_dst);
      if (!icp.ok()) continue;
      verified.push_back({icp->target_from_source, Agreement(icp->target_from_source, src, dst_tree, thr2)});
    }
    std::stable_sort(verified.begin(), verified.end(), by_score);
  }
  // Near-symmetric organs leave several poses that fit almost equally well: keep the distinct ones close to the
  // best for the full-resolution decision.
  std::vector<Verified> finalists;
  for (const Verified& v : verified) {
    if (static_cast<int>(finalists.size()) >= options.finalists ||
        v.score < options.finalist_score_ratio * verified[0].score)
      break;
    const bool repeat = std::any_of(finalists.begin(), finalists.end(), [&](const Verified& f) {
      return RotationDistance(f.pose, v.pose) < 10 * M_PI / 180 && TranslationDistance(f.pose, v.pose) < 3 * voxel;
    });
    if (!repeat) finalists.push_back(v);
  }
  for (const Verified& v : verified) {
    const bool repeat = std::any_of(result.hypotheses.begin(), result.hypotheses.end(), [&](const Rigid3& h) {
      return RotationDistance(h, v.pose) < 10 * M_PI / 180 && TranslationDistance(h, v.pose) < 3 * voxel;
    });
    if (!repeat) result.hypotheses.push_back(v.pose);
  }
  result.timing.verify_ms = MsSince(t0);

  // Decide between the finalists by how closely the source lies on the target's tangent planes at full
  // resolution, each after a short point-to-plane ICP on a subsample of the source; only the winner runs to
  // convergence on the full clouds.
  t0 = Clock::now();
  const std::vector<Eigen::Vector3d> full_normals =
      target_normals.empty() ? EstimateNormals(target) : target_normals;
  const Point3Tree full_tree(target);
  std::vector<Eigen::Vector3d> probe;
  const size_t stride = std::max<size_t>(1, source.size() / 4000);
  for (size_t i = 0; i < source.size(); i += stride) probe.push_back(source[i]);
  IcpOptions ro;
  ro.method = IcpMethod::kPointToPlane;
  ro.max_correspondence_mm = options.refine_voxels * voxel;
  ro.max_iterations = 15;
  const double plane_thr = 0.5 * voxel;
  double best_plane = -1;
  Rigid3 winner;
  for (const Verified& f : finalists) {
    Rigid3 pose = f.pose;
    if (finalists.size() > 1) {
      auto quick = RegisterIcp(probe, target, f.pose, ro, full_normals);
      if (!quick.ok()) continue;
      pose = quick->target_from_source;
    }
    const double score = PlaneAgreement(pose, probe, target, full_normals, full_tree, plane_thr * plane_thr);
    if (score > best_plane) {
      best_plane = score;
      result.coarse_target_from_source = f.pose;
      winner = pose;
    }
  }
  if (best_plane < 0) return Status::Error("global registration: no finalist could be refined (too little overlap?)");
  ro.max_iterations = options.refine_iterations;
  auto refined = RegisterIcp(source, target, winner, ro, full_normals);
  if (!refined.ok()) return Status::Error("global registration: final ICP failed: " + refined.status().message());
  result.target_from_source = refined->target_from_source;
  result.rmse = refined->rmse;
  result.fitness = refined->fitness;
  result.icp_iterations = refined->iterations;
  result.timing.refine_ms = MsSince(t0);
  result.ransac_inliers = CountInliers(result.coarse_target_from_source, matches, src, dst, thr2);
  result.finalists = finalists.size();
  result.timing.total_ms = MsSince(t_start);
  return result;
}

}  // namespace twinlabel
