#include "tracking/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <limits>
#include <cstdint>
#include <functional>
#include <memory>
#include <nanoflann.hpp>

#include "core/thread_pool.h"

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

// Fixed number of chunks of the correspondence search and the normal equations (independent of the thread count).
constexpr int kChunks = 16;
// Clouds smaller than this are registered on the calling thread (the hand-off would cost more than it saves).
constexpr size_t kParallelMinPoints = 4096;
// Once the pose settles only a few points need a search: below this many the hand-off to the pool costs more than
// the searches, and the iteration stays on the calling thread.
constexpr size_t kParallelMinSearches = 1024;
constexpr size_t kParallelMinPairs = 50000;
// Smallest margin (mm) beyond a point's last nearest distance searched for its second nearest target.
constexpr double kCertificateMarginMm = 0.25;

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

using ChunkRunner = std::function<void(size_t, const std::function<void(int, int64_t, int64_t)>&)>;

// Linearised point-to-plane (or symmetric, with summed normals) step: minimise sum ((R p + t - q) . n)^2. The normal
// equations are summed per fixed chunk of pairs and then in chunk order (the same sums with any thread count).
Rigid3 SolvePlane(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  const std::vector<Eigen::Vector3d>& n_dst, const std::vector<Eigen::Vector3d>* n_src,
                  const std::vector<Pair>& pairs, const ChunkRunner& for_chunks) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  // Per chunk the 21 distinct entries of the symmetric J J^T (upper triangle, row by row) and J r, spelled out:
  // Eigen's rankUpdate took a quarter of the whole registration here.
  struct Sums {
    double a[21] = {};
    double b[6] = {};
  };
  std::vector<Sums> sums(kChunks);
  for_chunks(pairs.size(), [&](int c, int64_t begin, int64_t end) {
    Sums acc;
    for (int64_t k = begin; k < end; ++k) {
      const Pair& pr = pairs[static_cast<size_t>(k)];
      const Eigen::Vector3d& p = src[pr.s];
      const Eigen::Vector3d& q = dst[pr.t];
      Eigen::Vector3d n = n_dst[pr.t];
      if (n_src) {
        const Eigen::Vector3d ns = (*n_src)[pr.s];
        n = n.dot(ns) >= 0 ? Eigen::Vector3d(n + ns) : Eigen::Vector3d(n - ns);
        if (n.norm() < 1e-9) continue;
        n.normalize();
      }
      const Eigen::Vector3d pxn = p.cross(n);
      const double J[6] = {pxn.x(), pxn.y(), pxn.z(), n.x(), n.y(), n.z()};
      const double r = (p - q).dot(n);
      int e = 0;
      for (int i = 0; i < 6; ++i) {
        for (int j = i; j < 6; ++j) acc.a[e++] += J[i] * J[j];
        acc.b[i] -= J[i] * r;
      }
    }
    sums[c] = acc;
  });
  Mat6 A = Mat6::Zero();
  Vec6 b = Vec6::Zero();
  for (int c = 0; c < kChunks; ++c) {
    int e = 0;
    for (int i = 0; i < 6; ++i) {
      for (int j = i; j < 6; ++j) A(i, j) += sums[c].a[e++];
      b(i) += sums[c].b[i];
    }
  }
  const Vec6 x = A.selfadjointView<Eigen::Upper>().ldlt().solve(b);
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d R =
      angle > 1e-12 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  return Rigid3(R, x.tail<3>());
}

// Interleaves the low 10 bits of x, y and z (Morton / Z-order code).
uint32_t Morton3(uint32_t x, uint32_t y, uint32_t z) {
  auto spread = [](uint32_t v) {
    v &= 0x3ff;
    v = (v | (v << 16)) & 0x030000ff;
    v = (v | (v << 8)) & 0x0300f00f;
    v = (v | (v << 4)) & 0x030c30c3;
    v = (v | (v << 2)) & 0x09249249;
    return v;
  };
  return spread(x) | (spread(y) << 1) | (spread(z) << 2);
}

// The points' indices in Z-order over their bounding box (1024 cells a side; ties keep the input order), into
// *order (keys, sorted: buffers of the sort).
void SpatialOrder(const std::vector<Eigen::Vector3d>& points, std::vector<uint64_t>* keys, std::vector<uint64_t>* sorted,
                  std::vector<uint32_t>* order) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& p : points)
    if (p.allFinite()) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d scale = (1023.0 / (hi - lo).array().max(1e-12)).matrix();
  keys->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d c = (points[i] - lo).cwiseProduct(scale);
    auto cell = [](double v) { return v >= 0 ? static_cast<uint32_t>(std::min(v, 1023.0)) : 0u; };  // NaN: 0
    (*keys)[i] = (static_cast<uint64_t>(Morton3(cell(c.x()), cell(c.y()), cell(c.z()))) << 32) | i;
  }
  // Stable LSD radix sort on the 30-bit code, 10 bits a pass (a comparison sort took 2 ms of a 20 ms registration).
  std::vector<uint64_t>& tmp = *sorted;
  tmp.resize(keys->size());
  for (int shift = 32; shift < 62; shift += 10) {
    std::array<uint32_t, 1025> start{};
    for (uint64_t k : *keys) ++start[((k >> shift) & 1023) + 1];
    for (int b = 0; b < 1024; ++b) start[b + 1] += start[b];
    for (uint64_t k : *keys) tmp[start[(k >> shift) & 1023]++] = k;
    keys->swap(tmp);
  }
  order->resize(points.size());
  for (size_t i = 0; i < keys->size(); ++i) (*order)[i] = static_cast<uint32_t>((*keys)[i]);
}

void Permute(const std::vector<Eigen::Vector3d>& v, const std::vector<uint32_t>& order, std::vector<Eigen::Vector3d>* out) {
  out->resize(order.size());
  for (size_t i = 0; i < order.size(); ++i) (*out)[i] = v[order[i]];
}

// Each source point's nearest target, kept with where it was searched from (q), its distance d1 there and a lower
// bound d2 on the distance of the second nearest (see the correspondence search).
struct Nearest {
  Eigen::Vector3d q;
  double d1 = 0, d2 = 0;
  uint32_t index = std::numeric_limits<uint32_t>::max();
};

// The buffers of one registration, kept per thread from call to call: fresh multi-megabyte vectors are page-faulted
// in on every call, which took a fifth of a registration's time in bench_icp.
struct Scratch {
  std::vector<uint64_t> keys, sorted;
  std::vector<uint32_t> target_order, source_order;
  std::vector<Eigen::Vector3d> dst, src, n_dst, n_src, moved, moved_normals;
  std::vector<Nearest> nearest;
  std::vector<Pair> pairs;
  std::vector<std::vector<Pair>> chunk_pairs;
};

Scratch& ThreadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

ThreadPool& SharedPool() {
  static ThreadPool pool(0);
  return pool;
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
  const bool symmetric = options.method == IcpMethod::kSymmetric;
  if (planar && target_normals.empty()) target_normals = EstimateNormals(target);
  if (symmetric && source_normals.empty()) source_normals = EstimateNormals(source);
  if (planar && target_normals.size() != target.size()) return Status::Error("one normal per target point needed");
  if (symmetric && source_normals.size() != source.size()) return Status::Error("one normal per source point needed");

  // Both clouds in Morton order: consecutive queries then walk the same tree cells over nearby target points, which
  // keeps the search in cache (the input order of a sampled or reconstructed cloud is often random).
  Scratch& scratch = ThreadScratch();
  SpatialOrder(target, &scratch.keys, &scratch.sorted, &scratch.target_order);
  SpatialOrder(source, &scratch.keys, &scratch.sorted, &scratch.source_order);
  Permute(target, scratch.target_order, &scratch.dst);
  Permute(source, scratch.source_order, &scratch.src);
  if (planar) Permute(target_normals, scratch.target_order, &scratch.n_dst);
  if (symmetric) Permute(source_normals, scratch.source_order, &scratch.n_src);
  const std::vector<Eigen::Vector3d>&dst = scratch.dst, &src = scratch.src, &n_dst = scratch.n_dst, &n_src = scratch.n_src;
  CloudAdaptor adaptor{dst};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();

  std::vector<double> schedule;
  if (options.multi_scale) schedule = {4 * options.max_correspondence_mm, 2 * options.max_correspondence_mm};
  schedule.push_back(options.max_correspondence_mm);

  // The correspondence search runs in kChunks fixed ranges of the source, on a pool when the cloud is large enough
  // to pay for it; the pairs are joined in chunk order, so the result is the same with any number of threads.
  std::unique_ptr<ThreadPool> own_pool;
  ThreadPool* pool = nullptr;
  if (options.threads != 1 && src.size() >= kParallelMinPoints) {
    if (options.threads == 0) {
      pool = &SharedPool();
    } else {
      own_pool = std::make_unique<ThreadPool>(options.threads);
      pool = own_pool.get();
    }
    if (pool->NumThreads() < 2) pool = nullptr;
  }
  // Runs fn over the kChunks ranges of [0, count): on the pool in one task per thread (each taking a run of whole
  // chunks) when `parallel`, else in order on this thread. The ranges, and so the sums, are the same either way.
  auto run_chunks = [&](size_t count, bool parallel, const std::function<void(int, int64_t, int64_t)>& fn) {
    const auto ranges = ChunkRanges(0, static_cast<int64_t>(count), kChunks);
    auto run = [&](int64_t first, int64_t last) {
      for (int64_t c = first; c < last; ++c) fn(static_cast<int>(c), ranges[c].first, ranges[c].second);
    };
    if (pool && parallel) {
      ParallelForChunks(*pool, 0, static_cast<int64_t>(ranges.size()), pool->NumThreads(),
                        [&](int, int64_t first, int64_t last) { run(first, last); });
    } else {
      run(0, static_cast<int64_t>(ranges.size()));
    }
  };
  // The normal equations are cheap (a few hundred ns per pair): on the pool only for very large clouds.
  auto for_chunks = [&](size_t count, const std::function<void(int, int64_t, int64_t)>& fn) {
    run_chunks(count, count >= kParallelMinPairs, fn);
  };

  IcpResult result;
  result.target_from_source = init;
  std::vector<Eigen::Vector3d>& moved = scratch.moved;
  std::vector<Eigen::Vector3d>& moved_normals = scratch.moved_normals;
  std::vector<Pair>& pairs = scratch.pairs;
  std::vector<std::vector<Pair>>& chunk_pairs = scratch.chunk_pairs;
  moved.resize(src.size());
  chunk_pairs.resize(kChunks);
  // Each point's nearest target is kept with where it was searched from (q), its distance d1 there and a lower
  // bound d2 on the distance of the second nearest. A point that has since moved by e with d1 + e < d2 - e still has
  // the same nearest target (every other one is at least d2 - e away, this one at most d1 + e), so its search is
  // skipped. Once ICP settles, most points move by micrometres and the search runs only near Voronoi boundaries.
  // The pairs are exactly the nearest neighbours either way (up to ties).
  std::vector<Nearest>& nearest = scratch.nearest;
  nearest.assign(src.size(), Nearest());
  size_t last_searches = src.size();
  auto correspond = [&](double max_d) {
    const Eigen::Matrix3d R = result.target_from_source.RotationMatrix();
    const Eigen::Vector3d t = result.target_from_source.translation;
    const double max_d2 = max_d * max_d;
    std::array<size_t, kChunks> searched{};
    // As many searches as the last time are expected: on the pool while that is worth it.
    run_chunks(src.size(), last_searches >= kParallelMinSearches, [&](int c, int64_t begin, int64_t end) {
      std::vector<Pair>& out = chunk_pairs[c];
      out.clear();
      for (int64_t k = begin; k < end; ++k) {
        const size_t i = static_cast<size_t>(k);
        moved[i] = R * src[i] + t;
        Nearest& nn = nearest[i];
        const bool known = nn.index != std::numeric_limits<uint32_t>::max();
        const double e = known ? (moved[i] - nn.q).norm() : 0.0;
        if (!known || nn.d1 + e >= nn.d2 - e) {
          uint32_t idx[2] = {0, 0};
          double d2[2] = {0, 0};
          nanoflann::KNNResultSet<double, uint32_t> found(2);
          found.init(idx, d2);
          // The search only accepts points closer than r. Near a known nearest target a ball somewhat larger than
          // its distance is enough: it holds the nearest, and a second one beyond r still bounds d2 from below.
          double r = max_d;
          if (known) r = std::min(max_d, (moved[i] - dst[nn.index]).norm() + std::max(3 * e, kCertificateMarginMm));
          d2[1] = r * r;
          tree.findNeighbors(found, moved[i].data(), nanoflann::SearchParams());
          ++searched[c];
          if (found.size() == 0) {
            nn.index = std::numeric_limits<uint32_t>::max();
            continue;
          }
          nn.q = moved[i];
          nn.index = idx[0];
          nn.d1 = std::sqrt(d2[0]);
          nn.d2 = found.size() == 2 ? std::sqrt(d2[1]) : r;  // none closer than r: a lower bound
        }
        const double d2 = (moved[i] - dst[nn.index]).squaredNorm();
        if (d2 <= max_d2) out.push_back({i, nn.index, d2});
      }
    });
    last_searches = 0;
    for (size_t n : searched) last_searches += n;
    pairs.clear();
    for (const auto& cp : chunk_pairs) pairs.insert(pairs.end(), cp.begin(), cp.end());
    if (options.trim_fraction < 1.0 && pairs.size() > 10) {
      const size_t keep = std::max<size_t>(3, static_cast<size_t>(pairs.size() * options.trim_fraction));
      std::nth_element(pairs.begin(), pairs.begin() + static_cast<long>(keep) - 1, pairs.end(),
                       [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
      pairs.resize(keep);
    }
    if (symmetric) {
      moved_normals.resize(src.size());
      for (size_t i = 0; i < src.size(); ++i) moved_normals[i] = R * n_src[i];
    }
  };
  for (size_t level = 0; level < schedule.size(); ++level) {
    for (int it = 0; it < options.max_iterations; ++it) {
      correspond(schedule[level]);
      if (pairs.size() < 6) return Status::Error("ICP found fewer than 6 correspondences: the initial pose is too far off");
      const Rigid3 step = options.method == IcpMethod::kPointToPoint
                              ? SolvePointToPoint(moved, dst, pairs)
                              : SolvePlane(moved, dst, n_dst, symmetric ? &moved_normals : nullptr, pairs, for_chunks);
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
