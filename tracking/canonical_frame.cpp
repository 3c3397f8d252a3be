#include "tracking/canonical_frame.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tracking/point_kdtree.h"

namespace twinlabel {
namespace {

struct Moments {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  bool volume_weighted = false;
  double signed_volume = 0;
};

// Volume moments of the solid (tetrahedra from a reference point) when closed, else surface moments.
StatusOr<Moments> MeshMoments(const TriangleMesh& mesh) {
  const Eigen::Vector3d ref = mesh.Bounds().Center();
  double volume = 0, area = 0;
  Eigen::Vector3d v1 = Eigen::Vector3d::Zero(), a1 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d v2 = Eigen::Matrix3d::Zero(), a2 = Eigen::Matrix3d::Zero();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>() - ref;
    const Eigen::Vector3d b = mesh.positions[f[1]].cast<double>() - ref;
    const Eigen::Vector3d c = mesh.positions[f[2]].cast<double>() - ref;
    const Eigen::Vector3d s = a + b + c;
    const Eigen::Matrix3d outer = a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose();
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    v1 += v * s / 4.0;
    v2 += v / 20.0 * outer;
    const double t = 0.5 * (b - a).cross(c - a).norm();
    area += t;
    a1 += t * s / 3.0;
    a2 += t / 12.0 * outer;
  }
  if (!(area > 1e-9)) return Status::Error("the mesh has zero surface area");
  Moments m;
  m.signed_volume = volume;
  m.volume_weighted = mesh.IsWatertight() && std::abs(volume) > 1e-3 * std::pow(area, 1.5) / 10.0;
  const Eigen::Vector3d c = m.volume_weighted ? Eigen::Vector3d(v1 / volume) : Eigen::Vector3d(a1 / area);
  const Eigen::Matrix3d second = m.volume_weighted ? Eigen::Matrix3d(v2 / volume) : Eigen::Matrix3d(a2 / area);
  m.centre = c + ref;
  m.covariance = second - c * c.transpose();
  return m;
}

}  // namespace

bool CanonicalFrameOptions::Check() const {
  return samples >= 500 && concavity_radius_fraction > 0 && concavity_radius_fraction < 1 && hilum_band_fraction > 0 &&
         hilum_band_fraction <= 1 && max_hilum_to_axis_rad >= 0 && min_long_axis_ratio >= 1 && min_width_axis_ratio >= 1;
}

Rigid3 CanonicalFrame::CanonicalFromMesh() const {
  if (mirrored) throw std::logic_error("CanonicalFromMesh: a mirrored canonical frame is not a rigid transform");
  const Eigen::Matrix3d R = axes.transpose();
  return Rigid3(R, -(R * origin));
}

StatusOr<CanonicalFrame> ComputeCanonicalFrame(const TriangleMesh& mesh, const CanonicalFrameOptions& options) {
  if (!options.Check()) throw std::invalid_argument("CanonicalFrameOptions out of range");
  if (Status s = mesh.Validate(true); !s.ok()) return s.WithContext("canonical frame");
  if (mesh.NumVertices() < 20 || mesh.NumFaces() < 10)
    return Status::Error("canonical frame: too few vertices or faces (" + std::to_string(mesh.NumVertices()) +
                         " vertices, " + std::to_string(mesh.NumFaces()) + " faces; needs 20 and 10)");
  auto moments = MeshMoments(mesh);
  if (!moments.ok()) return moments.status().WithContext("canonical frame");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(moments->covariance);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (!lambda.allFinite() || !(lambda[2] > 0)) return Status::Error("canonical frame: degenerate second moments");
  const double long_ratio = lambda[2] / std::max(lambda[1], 1e-12);
  if (long_ratio < options.min_long_axis_ratio)
    return Status::Error("canonical frame: the mesh is nearly spherical (long/middle variance ratio " +
                         std::to_string(long_ratio) + " < " + std::to_string(options.min_long_axis_ratio) +
                         "), so it has no long axis");
  const Eigen::Vector3d c = moments->centre;
  Eigen::Vector3d z_axis = eig.eigenvectors().col(2).normalized();

  std::vector<Eigen::Vector3d> normals;
  const std::vector<Eigen::Vector3d> pts = mesh.SamplePoints(static_cast<size_t>(options.samples), options.seed, &normals);
  // Outward normals: by the volume's sign when closed, else by their majority pointing away from the centre.
  double outward = 0;
  for (size_t i = 0; i < pts.size(); ++i) outward += normals[i].dot(pts[i] - c);
  const bool flip = moments->volume_weighted ? moments->signed_volume < 0 : outward < 0;
  if (flip)
    for (auto& n : normals) n = -n;

  // Superior pole: the wider end.
  double z_min = 0, z_max = 0;
  for (const auto& p : pts) {
    const double z = (p - c).dot(z_axis);
    z_min = std::min(z_min, z);
    z_max = std::max(z_max, z);
  }
  double r_plus = 0, r_minus = 0;
  int n_plus = 0, n_minus = 0;
  for (const auto& p : pts) {
    const Eigen::Vector3d d = p - c;
    const double z = d.dot(z_axis);
    const double r = (d - z * z_axis).norm();
    if (z >= 0.4 * z_max && z <= 0.9 * z_max) r_plus += r, ++n_plus;
    if (z <= 0.4 * z_min && z >= 0.9 * z_min) r_minus += r, ++n_minus;
  }
  if (n_plus == 0 || n_minus == 0) return Status::Error("canonical frame: no surface near one of the poles");
  r_plus /= n_plus;
  r_minus /= n_minus;
  CanonicalFrame frame;
  if (r_minus > r_plus) {
    z_axis = -z_axis;
    std::swap(z_min, z_max);
    z_min = -z_min, z_max = -z_max;
  }
  frame.pole_width_ratio = std::max(r_plus, r_minus) / std::max(std::min(r_plus, r_minus), 1e-12);

  // Hilum: concave samples in the central band.
  const double half_extent = 0.5 * (z_max - z_min);
  const double radius = options.concavity_radius_fraction * half_extent;
  const Point3Tree tree(pts);
  std::vector<std::pair<uint32_t, double>> found;
  std::vector<size_t> band;
  std::vector<double> kappa;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double z = (pts[i] - c).dot(z_axis);
    if (std::abs(z) > options.hilum_band_fraction * half_extent) continue;
    found.clear();
    tree.Radius(pts[i].data(), radius * radius, &found);
    if (found.size() < 8) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& [j, d2] : found) mean += pts[j];
    mean /= static_cast<double>(found.size());
    band.push_back(i);
    kappa.push_back((mean - pts[i]).dot(normals[i]) / radius);
  }
  if (band.size() < 20) return Status::Error("canonical frame: too few surface samples near the centre");
  Eigen::Vector3d direction = Eigen::Vector3d::Zero(), hilum = Eigen::Vector3d::Zero();
  double weight = 0, concavity_sum = 0;
  for (size_t k = 0; k < band.size(); ++k) {
    const double w = kappa[k];
    if (w <= 0) continue;
    const Eigen::Vector3d d = pts[band[k]] - c;
    direction += w * (d - d.dot(z_axis) * z_axis);
    hilum += w * pts[band[k]];
    weight += w;
    concavity_sum += w * kappa[k];
  }
  if (!(weight > 0) || direction.norm() < 1e-9 * weight)
    return Status::Error("canonical frame: no concave region near the centre, so no hilum to orient X");
  direction.normalize();
  frame.hilum_point = hilum / weight;
  frame.hilum_concavity = concavity_sum / weight;

  Eigen::Vector3d x_axis;
  const double width_ratio = lambda[1] / std::max(lambda[0], 1e-12);
  Eigen::Vector3d middle = eig.eigenvectors().col(1).normalized();
  if (middle.dot(direction) < 0) middle = -middle;
  if (width_ratio >= options.min_width_axis_ratio && middle.dot(direction) >= std::cos(options.max_hilum_to_axis_rad)) {
    x_axis = middle;
  } else {
    x_axis = (direction - direction.dot(z_axis) * z_axis).normalized();
  }
  Eigen::Vector3d y_axis = z_axis.cross(x_axis).normalized();
  if (options.mirror) y_axis = -y_axis;
  frame.origin = c;
  frame.axes.col(0) = x_axis;
  frame.axes.col(1) = y_axis;
  frame.axes.col(2) = z_axis;
  frame.variances = (frame.axes.transpose() * moments->covariance * frame.axes).diagonal();
  frame.volume_weighted = moments->volume_weighted;
  frame.mirrored = options.mirror;
  return frame;
}

StatusOr<PrincipalFrame> ComputePrincipalFrame(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return Status::Error("principal frame: needs at least 4 points");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    if (!p.allFinite()) return Status::Error("principal frame: non-finite point");
    mean += p;
  }
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  cov /= static_cast<double>(points.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();
  if (!(lambda[2] > 0) || lambda[1] < 1e-9 * lambda[2])
    return Status::Error("principal frame: the points lie on a line (or a single point)");
  PrincipalFrame frame;
  frame.origin = mean;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector3d axis = eig.eigenvectors().col(2 - k).normalized();
    double third = 0;
    for (const auto& p : points) third += std::pow((p - mean).dot(axis), 3);
    if (third < 0) axis = -axis;
    frame.axes.col(k) = axis;
  }
  frame.axes.col(2) = frame.axes.col(0).cross(frame.axes.col(1)).normalized();
  frame.variances = Eigen::Vector3d(lambda[2], lambda[1], lambda[0]);
  return frame;
}

std::vector<Eigen::Matrix3d> AxisFlipRotations() {
  std::vector<Eigen::Matrix3d> out;
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(-1, -1, 1), Eigen::Vector3d(-1, 1, -1),
                                  Eigen::Vector3d(1, -1, -1)})
    out.push_back(d.asDiagonal());
  return out;
}

}  // namespace twinlabel
