#include "tracking/prototype_registration.h"

#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include "tracking/icp.h"
#include "tracking/point_kdtree.h"

namespace twinlabel {
namespace {

std::vector<Eigen::Vector3d> Transformed(const std::vector<Eigen::Vector3d>& pts, const Rigid3& T) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.push_back(T * p);
  return out;
}

std::vector<Eigen::Vector3d> Subsample(const std::vector<Eigen::Vector3d>& pts, size_t max_points) {
  if (pts.size() <= max_points) return pts;
  std::vector<Eigen::Vector3d> out;
  out.reserve(max_points);
  for (size_t k = 0; k < max_points; ++k) out.push_back(pts[k * pts.size() / max_points]);
  return out;
}

// Mean of the smallest `keep` fraction of the values (all of them when keep >= 1).
double TrimmedMean(std::vector<double> values, double keep) {
  if (values.empty()) return 0;
  const size_t n = std::clamp<size_t>(static_cast<size_t>(std::ceil(keep * static_cast<double>(values.size()))), 1,
                                      values.size());
  if (n < values.size()) std::nth_element(values.begin(), values.begin() + static_cast<long>(n), values.end());
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += values[i];
  return sum / static_cast<double>(n);
}

double MeanSquaredNearest(const std::vector<Eigen::Vector3d>& query, const Point3Tree& tree, double keep = 1.0) {
  std::vector<double> d2s;
  d2s.reserve(query.size());
  for (const auto& p : query) {
    uint32_t index;
    double d2 = 0;
    if (tree.Nearest(p.data(), &index, &d2)) d2s.push_back(d2);
  }
  return TrimmedMean(std::move(d2s), keep);
}

// Mean squared distance of the points from their centroid across the frame's Z axis (in its X-Y plane).
double CrossAxisMoment(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3d& axes) {
  if (points.empty()) return 1.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  double sum = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - c;
    sum += std::pow(d.dot(axes.col(0)), 2) + std::pow(d.dot(axes.col(1)), 2);
  }
  return std::max(1e-12, sum / static_cast<double>(points.size()));
}

// Rigid transform mapping frame a onto frame b with the axis flip S: b.origin + B S A^T (p - a.origin).
Rigid3 FrameAlignment(const Eigen::Vector3d& a_origin, const Eigen::Matrix3d& a_axes, const Eigen::Vector3d& b_origin,
                      const Eigen::Matrix3d& b_axes, const Eigen::Matrix3d& flip) {
  const Eigen::Matrix3d R = OrthonormaliseRotation(b_axes * flip * a_axes.transpose());
  return Rigid3(R, b_origin - R * a_origin);
}

// RMS of point-to-plane distances of query points to their nearest target points (with target normals).
double MeanSquaredToPlane(const std::vector<Eigen::Vector3d>& query, const std::vector<Eigen::Vector3d>& target,
                          const std::vector<Eigen::Vector3d>& normals, const Point3Tree& tree, double keep) {
  std::vector<double> d2s;
  d2s.reserve(query.size());
  for (const auto& p : query) {
    uint32_t index = 0;
    double d2 = 0;
    if (!tree.Nearest(p.data(), &index, &d2)) continue;
    const double along = (p - target[index]).dot(normals[index]);
    d2s.push_back(std::min(along * along, d2));
  }
  return TrimmedMean(std::move(d2s), keep);
}

// Symmetric point-to-plane RMS (mm): free of the sampling-spacing floor of point-to-point distances. Each
// direction keeps its best `keep` fraction: a twin cropped by the CT's field of view has no counterpart for part
// of the prototype, and those distances must not decide between hypotheses.
double SymmetricPlaneRms(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& source_normals,
                         const std::vector<Eigen::Vector3d>& target, const std::vector<Eigen::Vector3d>& target_normals,
                         const Rigid3& target_from_source, double keep) {
  const std::vector<Eigen::Vector3d> moved = Transformed(source, target_from_source);
  std::vector<Eigen::Vector3d> moved_normals;
  for (const auto& n : source_normals) moved_normals.push_back(target_from_source.rotation * n);
  const Point3Tree target_tree(target), source_tree(moved);
  return std::sqrt(0.5 * (MeanSquaredToPlane(moved, target, target_normals, target_tree, keep) +
                          MeanSquaredToPlane(target, moved, moved_normals, source_tree, keep)));
}

struct Hypothesis {
  int index = 0;  // into AxisFlipRotations()
  Rigid3 coarse, refined;
  double coarse_rms = 0;
  double score = 0;  // trimmed symmetric point-to-plane RMS after the short ICP, flips weighted by 1.1
};

// Tries the 4 axis flips between the frames, each refined by a short ICP and scored by trimmed symmetric RMS;
// returns them best first.
StatusOr<std::vector<Hypothesis>> RankHypotheses(const std::vector<Eigen::Vector3d>& source,
                                                 const std::vector<Eigen::Vector3d>& source_normals,
                                                 const std::vector<Eigen::Vector3d>& target,
                                                 const std::vector<Eigen::Vector3d>& target_normals,
                                                 const Eigen::Vector3d& s_origin, const Eigen::Matrix3d& s_axes,
                                                 const Eigen::Vector3d& t_origin, const Eigen::Matrix3d& t_axes,
                                                 double max_distance, int iterations, double keep) {
  const std::vector<Eigen::Matrix3d> flips = AxisFlipRotations();
  std::vector<Hypothesis> out;
  for (size_t k = 0; k < flips.size(); ++k) {
    Hypothesis h;
    h.index = static_cast<int>(k);
    h.coarse = FrameAlignment(s_origin, s_axes, t_origin, t_axes, flips[k]);
    IcpOptions o;
    o.method = IcpMethod::kPointToPlane;
    o.max_correspondence_mm = max_distance;
    o.max_iterations = iterations;
    o.multi_scale = true;
    auto r = RegisterIcp(source, target, h.coarse, o, target_normals);
    if (!r.ok()) return r.status();
    h.refined = r->target_from_source;
    // The frames' own orientation (k = 0) wins unless a flip fits clearly better (by 10 %).
    h.score = SymmetricPlaneRms(source, source_normals, target, target_normals, h.refined, keep) * (k == 0 ? 1.0 : 1.1);
    h.coarse_rms = SymmetricRmsDistance(source, target, h.coarse);
    out.push_back(h);
  }
  std::stable_sort(out.begin(), out.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.score < b.score; });
  return out;
}

}  // namespace

double SymmetricRmsDistance(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                            const Rigid3& target_from_source, double keep) {
  if (source.empty() || target.empty()) return 0;
  const std::vector<Eigen::Vector3d> moved = Transformed(source, target_from_source);
  const Point3Tree target_tree(target), source_tree(moved);
  return std::sqrt(0.5 * (MeanSquaredNearest(moved, target_tree, keep) + MeanSquaredNearest(target, source_tree, keep)));
}

StatusOr<NonRigidResult> RegisterNonRigid(const TriangleMesh& templ, const std::vector<Eigen::Vector3d>& target,
                                          const NonRigidOptions& options) {
  if (!options.Check()) throw std::invalid_argument("NonRigidOptions out of range");
  if (Status s = templ.Validate(true); !s.ok()) return s.WithContext("non-rigid template");
  if (target.size() < 10) return Status::Error("non-rigid: the target has fewer than 10 points");
  // Weld equal positions so that the edges connect the whole surface.
  std::map<std::array<float, 3>, uint32_t> ids;
  std::vector<uint32_t> weld(templ.NumVertices());
  std::vector<Eigen::Vector3d> v0;
  for (size_t i = 0; i < templ.NumVertices(); ++i) {
    const auto& p = templ.positions[i];
    auto [it, inserted] = ids.try_emplace({p.x(), p.y(), p.z()}, static_cast<uint32_t>(v0.size()));
    if (inserted) v0.push_back(p.cast<double>());
    weld[i] = it->second;
  }
  const int n = static_cast<int>(v0.size());
  std::vector<uint64_t> edges;
  for (const auto& f : templ.faces)
    for (int e = 0; e < 3; ++e) {
      uint64_t a = weld[f[e]], b = weld[f[(e + 1) % 3]];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      edges.push_back(a << 32 | b);
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<Eigen::Triplet<double>> lap;
  std::vector<double> degree(n, 0);
  for (uint64_t e : edges) {
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    lap.emplace_back(a, b, -1.0);
    lap.emplace_back(b, a, -1.0);
    degree[a] += 1, degree[b] += 1;
  }
  for (int i = 0; i < n; ++i) lap.emplace_back(i, i, degree[i]);
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(lap.begin(), lap.end());

  const Point3Tree tree(target);
  const double max2 = options.max_distance_mm * options.max_distance_mm;
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n, 3);
  // Nearest target point of each current vertex; returns the RMS of the pulled ones and their count.
  Eigen::MatrixXd Q(n, 3);
  Eigen::VectorXd w(n);
  auto pair_up = [&](int* pulled) {
    double sum = 0;
    *pulled = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d v = v0[i] + D.row(i).transpose();
      uint32_t index = 0;
      double d2 = 0;
      tree.Nearest(v.data(), &index, &d2);
      Q.row(i) = target[index].transpose();
      w[i] = d2 < max2 ? 1.0 : 0.0;
      if (d2 < max2) sum += d2, ++*pulled;
    }
    return *pulled > 0 ? std::sqrt(sum / *pulled) : 0.0;
  };
  NonRigidResult result;
  int pulled = 0;
  result.rms_before = pair_up(&pulled);
  if (pulled == 0) return Status::Error("non-rigid: no template vertex lies within max_distance of the target");
  Eigen::MatrixXd V0(n, 3);
  for (int i = 0; i < n; ++i) V0.row(i) = v0[i].transpose();
  for (double stiffness : options.stiffness) {
    for (int it = 0; it < options.iterations_per_stiffness; ++it) {
      if (it > 0 || result.iterations > 0) pair_up(&pulled);
      Eigen::SparseMatrix<double> A = stiffness * L;
      for (int i = 0; i < n; ++i) A.coeffRef(i, i) += w[i] + 1e-6;
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
      cg.setMaxIterations(options.cg_iterations);
      cg.setTolerance(1e-8);
      cg.compute(A);
      const Eigen::MatrixXd rhs = w.asDiagonal() * (Q - V0);
      for (int c = 0; c < 3; ++c) {
        const Eigen::VectorXd guess = D.col(c);
        D.col(c) = cg.solveWithGuess(rhs.col(c), guess);
      }
      ++result.iterations;
    }
  }
  result.rms_after = pair_up(&pulled);
  result.fitness = static_cast<double>(pulled) / n;
  result.deformed.resize(templ.NumVertices());
  for (size_t i = 0; i < templ.NumVertices(); ++i) result.deformed[i] = v0[weld[i]] + D.row(weld[i]).transpose();
  return result;
}

bool PrototypeRegistrationOptions::Check() const {
  return frame.Check() && samples >= 200 && icp_max_distance_mm > 0 && icp_iterations > 0 &&
         hypothesis_icp_iterations > 0 && score_keep_fraction > 0 && score_keep_fraction <= 1 &&
         close_hypothesis_ratio >= 1 && nonrigid.Check();
}

StatusOr<PrototypeRegistrationResult> RegisterToPrototype(const TriangleMesh& twin_in, const TriangleMesh& prototype,
                                                          const PrototypeRegistrationOptions& options) {
  if (!options.Check()) throw std::invalid_argument("PrototypeRegistrationOptions out of range");
  const auto start = std::chrono::steady_clock::now();
  PrototypeRegistrationResult result;
  TriangleMesh twin = twin_in;
  CanonicalFrameOptions fo = options.frame;
  fo.mirror = false;
  if (options.mirror_twin) {
    auto f = ComputeCanonicalFrame(twin, fo);
    if (!f.ok()) return f.status().WithContext("twin");
    const Eigen::Matrix3d M = f->axes * Eigen::Vector3d(1, -1, 1).asDiagonal() * f->axes.transpose();
    result.mirrored = true;
    result.mirror_linear = M;
    result.mirror_offset = f->origin - M * f->origin;
    for (auto& p : twin.positions) p = (M * p.cast<double>() + result.mirror_offset).cast<float>();
    for (auto& face : twin.faces) std::swap(face[1], face[2]);
    twin.normals.clear();
  }
  auto tf = ComputeCanonicalFrame(twin, fo);
  if (!tf.ok()) return tf.status().WithContext("twin");
  auto pf = ComputeCanonicalFrame(prototype, fo);
  if (!pf.ok()) return pf.status().WithContext("prototype");
  result.twin_frame = *tf;
  result.prototype_frame = *pf;

  std::vector<Eigen::Vector3d> twin_normals, proto_normals;
  const size_t count = static_cast<size_t>(options.samples);
  const std::vector<Eigen::Vector3d> twin_raw = twin.SamplePoints(count, options.seed, &twin_normals);
  const std::vector<Eigen::Vector3d> proto_pts = prototype.SamplePoints(count, options.seed + 1, &proto_normals);
  // Scale the twin about its centre to the prototype's size: the ratio of the surface samples' second moments
  // across the long axis. The same estimator on both (a cropped twin is open, so its canonical frame is
  // area-weighted while a closed prototype's is volume-weighted), and not along Z, which loses a third when a
  // pole cap is cropped away. The nearest-pair refinement below finishes the estimate.
  const double s0 = options.estimate_scale ? std::sqrt(CrossAxisMoment(proto_pts, pf->axes) /
                                                       CrossAxisMoment(twin_raw, tf->axes))
                                           : 1.0;
  std::vector<Eigen::Vector3d> twin_pts;
  for (const auto& p : twin_raw) twin_pts.push_back(tf->origin + s0 * (p - tf->origin));

  const double d = options.icp_max_distance_mm;
  auto ranked = RankHypotheses(twin_pts, twin_normals, proto_pts, proto_normals, tf->origin, tf->axes, pf->origin,
                               pf->axes, 4 * d, options.hypothesis_icp_iterations, options.score_keep_fraction);
  if (!ranked.ok()) return ranked.status();

  // Each hypothesis scoring within options.close_hypothesis_ratio of the best is refined in full (ICP both ways,
  // scale) and the best final fit wins: a nearly symmetric kidney with a pole cropped fits a 180-degree turn
  // almost as well as the truth after the short ICP, but not after the full one.
  struct Candidate {
    const Hypothesis* hypothesis = nullptr;
    double forward_rms = 0, backward_rms = 0, score = 0;
    bool backward = false;
    int iterations = 0;
    double scale = 1;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
  };
  std::optional<Candidate> best;
  const Point3Tree proto_tree(proto_pts);
  for (const Hypothesis& h : *ranked) {
    if (best && h.score > options.close_hypothesis_ratio * ranked->front().score) break;
    Candidate c;
    c.hypothesis = &h;
    IcpOptions o;
    o.method = IcpMethod::kPointToPlane;
    o.max_correspondence_mm = d;
    o.max_iterations = options.icp_iterations;
    o.multi_scale = true;
    auto fwd = RegisterIcp(twin_pts, proto_pts, h.refined, o, proto_normals);
    if (!fwd.ok()) return fwd.status().WithContext("forward ICP");
    auto bwd = RegisterIcp(proto_pts, twin_pts, h.refined.Inverse(), o, twin_normals);
    if (!bwd.ok()) return bwd.status().WithContext("backward ICP");
    const Rigid3 fwd_pose = fwd->target_from_source, bwd_pose = bwd->target_from_source.Inverse();
    c.forward_rms = SymmetricRmsDistance(twin_pts, proto_pts, fwd_pose);
    c.backward_rms = SymmetricRmsDistance(twin_pts, proto_pts, bwd_pose);
    // Chosen by the trimmed figure (a cropped twin), reported by the plain one.
    c.backward = SymmetricRmsDistance(twin_pts, proto_pts, bwd_pose, options.score_keep_fraction) <
                 SymmetricRmsDistance(twin_pts, proto_pts, fwd_pose, options.score_keep_fraction);
    const Rigid3 scaled_pose = c.backward ? bwd_pose : fwd_pose;
    c.iterations = c.backward ? bwd->iterations : fwd->iterations;
    // Similarity prototype = scale * R * twin + t, then refined on nearest pairs (Umeyama) when the scale is free.
    c.scale = s0;
    c.R = scaled_pose.RotationMatrix();
    c.t = c.R * (tf->origin * (1.0 - s0)) + scaled_pose.translation;
    if (options.estimate_scale) {
      for (int it = 0; it < 30; ++it) {
        Eigen::Matrix3Xd src(3, twin_raw.size()), dst(3, twin_raw.size());
        int m = 0;
        for (const auto& p : twin_raw) {
          const Eigen::Vector3d q = c.scale * (c.R * p) + c.t;
          uint32_t index = 0;
          double d2 = 0;
          if (!proto_tree.Nearest(q.data(), &index, &d2) || d2 > d * d) continue;
          src.col(m) = p;
          dst.col(m) = proto_pts[index];
          ++m;
        }
        if (m < 10) break;
        const Eigen::Matrix4d T = Eigen::umeyama(src.leftCols(m), dst.leftCols(m), true);
        const double new_scale = std::cbrt(T.block<3, 3>(0, 0).determinant());
        const Eigen::Matrix3d new_R = T.block<3, 3>(0, 0) / new_scale;
        const double change =
            std::abs(new_scale - c.scale) + (new_R - c.R).norm() + 1e-3 * (T.block<3, 1>(0, 3) - c.t).norm();
        c.scale = new_scale, c.R = OrthonormaliseRotation(new_R), c.t = T.block<3, 1>(0, 3);
        if (change < 1e-7) break;
      }
    }
    std::vector<Eigen::Vector3d> moved, moved_normals;
    moved.reserve(twin_raw.size());
    moved_normals.reserve(twin_normals.size());
    for (const auto& p : twin_raw) moved.push_back(c.scale * (c.R * p) + c.t);
    for (const auto& n : twin_normals) moved_normals.push_back(c.R * n);
    // Point-to-plane (no sampling-spacing floor, which hides the difference); as in the ranking, a flip of the
    // frames must fit clearly better, since different patients fit either way.
    c.score = SymmetricPlaneRms(moved, moved_normals, proto_pts, proto_normals, Rigid3::Identity(),
                                options.score_keep_fraction) *
              (h.index == 0 ? 1.0 : 1.1);
    if (!best || c.score < best->score) best = c;
  }
  const Hypothesis& chosen = *best->hypothesis;
  result.hypothesis = chosen.index;
  result.coarse_prototype_from_twin = chosen.coarse;
  result.coarse_rms = chosen.coarse_rms;
  result.forward_rms = best->forward_rms;
  result.backward_rms = best->backward_rms;
  result.backward = best->backward;
  result.rigid_rms = std::min(result.forward_rms, result.backward_rms);
  result.icp_iterations = best->iterations;
  const double scale = best->scale;
  const Eigen::Matrix3d R = best->R;
  const Eigen::Vector3d t = best->t;
  result.scale = scale;
  // Rigid part: the similarity with its scale taken out about the prototype's centre of mass.
  const Eigen::Vector3d cp = pf->origin;
  result.prototype_from_twin = Rigid3(R, (t - cp) / scale + cp);
  auto similarity = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return scale * (R * p) + t; };

  // Shape difference per twin vertex against a dense sampling of the prototype.
  const std::vector<Eigen::Vector3d> dense = prototype.SamplePoints(std::max<size_t>(20000, 4 * count), options.seed + 2);
  const Point3Tree dense_tree(dense);
  result.twin_vertex_distance_mm.reserve(twin.NumVertices());
  for (const auto& v : twin.positions) {
    const Eigen::Vector3d p = similarity(v.cast<double>());
    uint32_t index = 0;
    double d2 = 0;
    dense_tree.Nearest(p.data(), &index, &d2);
    result.twin_vertex_distance_mm.push_back(std::sqrt(d2));
  }

  if (options.non_rigid) {
    std::vector<Eigen::Vector3d> target;
    for (const auto& p : twin_raw) target.push_back(similarity(p));
    for (const auto& v : twin.positions) target.push_back(similarity(v.cast<double>()));
    auto nr = RegisterNonRigid(prototype, target, options.nonrigid);
    if (!nr.ok()) return nr.status();
    result.nonrigid = std::move(*nr);
    result.has_nonrigid = true;
  }
  result.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

StatusOr<AlignResult> AlignPointSets(const std::vector<Eigen::Vector3d>& source_in,
                                     const std::vector<Eigen::Vector3d>& target_in, const AlignOptions& options) {
  if (!options.Check()) throw std::invalid_argument("AlignOptions out of range");
  const std::vector<Eigen::Vector3d> source = Subsample(source_in, options.max_points);
  const std::vector<Eigen::Vector3d> target = Subsample(target_in, options.max_points);
  auto sf = ComputePrincipalFrame(source);
  if (!sf.ok()) return sf.status().WithContext("source");
  auto tf = ComputePrincipalFrame(target);
  if (!tf.ok()) return tf.status().WithContext("target");
  BoundingBox box;
  for (const auto& p : target) box.Extend(p);
  const double d = options.icp_max_distance_mm > 0 ? options.icp_max_distance_mm : 0.02 * box.Diagonal();
  if (!(d > 0)) return Status::Error("align: the target has no extent");
  const std::vector<Eigen::Vector3d> normals = EstimateNormals(target), source_normals = EstimateNormals(source);
  auto ranked = RankHypotheses(source, source_normals, target, normals, sf->origin, sf->axes, tf->origin, tf->axes,
                               4 * d, options.hypothesis_icp_iterations, options.score_keep_fraction);
  if (!ranked.ok()) return ranked.status();
  const Hypothesis* h = &ranked->front();
  IcpOptions o;
  o.method = IcpMethod::kPointToPlane;
  o.max_correspondence_mm = d;
  o.max_iterations = options.icp_iterations;
  o.multi_scale = true;
  auto r = RegisterIcp(source, target, h->refined, o, normals);
  if (!r.ok()) return r.status();
  AlignResult out;
  out.target_from_source = r->target_from_source;
  out.rmse = r->rmse;
  out.fitness = r->fitness;
  out.iterations = r->iterations;
  out.hypothesis = h->index;
  out.symmetric_rms = SymmetricRmsDistance(source, target, out.target_from_source);
  return out;
}

std::vector<Eigen::Vector3f> DistanceColors(const std::vector<double>& distances_mm, double max_mm) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(distances_mm.size());
  for (double dist : distances_mm) {
    const float t = static_cast<float>(std::clamp(max_mm > 0 ? dist / max_mm : 0.0, 0.0, 1.0));
    out.push_back(t < 0.5f ? Eigen::Vector3f(0, 2 * t, 1 - 2 * t) : Eigen::Vector3f(2 * t - 1, 2 - 2 * t, 0));
  }
  return out;
}

}  // namespace twinlabel
