#include "core/rigid3.h"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace twinlabel {
namespace {

Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// Left Jacobian of SO(3) and its inverse, with series expansions near zero.
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Hat(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / t2 * W + (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Eigen::Matrix3d LeftJacobianInverse(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Hat(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 12.0;
  const double half = 0.5 * theta;
  const double cot_term = (1.0 - half * std::cos(half) / std::sin(half)) / (theta * theta);
  return Eigen::Matrix3d::Identity() - 0.5 * W + cot_term * W * W;
}

Eigen::Vector3d QuaternionLog(Eigen::Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // shortest rotation, angle in [0, pi]
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // first order
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(theta, w / theta));
}

}  // namespace

Rigid3::Rigid3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : rotation(q), translation(t) {
  const double n = q.norm();
  if (!(n > 1e-12) || !std::isfinite(n)) throw std::invalid_argument("Rigid3: quaternion is zero or not finite");
  rotation.coeffs() /= n;
}

Rigid3::Rigid3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t)
    : Rigid3(Eigen::Quaterniond(OrthonormaliseRotation(R)), t) {}

Rigid3 Rigid3::operator*(const Rigid3& b_from_a) const {
  Rigid3 out;
  out.rotation = (rotation * b_from_a.rotation).normalized();
  out.translation = rotation * b_from_a.translation + translation;
  return out;
}

Rigid3 Rigid3::Inverse() const {
  Rigid3 out;
  out.rotation = rotation.conjugate();
  out.translation = -(out.rotation * translation);
  return out;
}

Eigen::Matrix4d Rigid3::ToMatrix4() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = RotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Rigid3 Rigid3::FromMatrix4(const Eigen::Matrix4d& m) {
  return Rigid3(Eigen::Matrix3d(m.topLeftCorner<3, 3>()), Eigen::Vector3d(m.topRightCorner<3, 1>()));
}

std::array<double, 9> Rigid3::RotationRowMajor() const {
  const Eigen::Matrix3d R = RotationMatrix();
  std::array<double, 9> r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = R(i, j);
  return r;
}

Rigid3 Rigid3::FromRowMajor(const std::array<double, 9>& r, const Eigen::Vector3d& t) {
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = r[3 * i + j];
  return Rigid3(R, t);
}

Rigid3 Rigid3::Exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d omega = xi.tail<3>();
  Rigid3 out;
  out.rotation = QuaternionExp(omega);
  out.translation = LeftJacobian(omega) * rho;
  return out;
}

Vector6d Rigid3::Log() const {
  const Eigen::Vector3d omega = QuaternionLog(rotation);
  Vector6d xi;
  xi.head<3>() = LeftJacobianInverse(omega) * translation;
  xi.tail<3>() = omega;
  return xi;
}

bool Rigid3::IsValid() const {
  if (!rotation.coeffs().allFinite() || !translation.allFinite()) return false;
  return std::abs(rotation.norm() - 1.0) < 1e-6;
}

bool Rigid3::IsApprox(const Rigid3& other, double angle_tol_rad, double trans_tol_mm) const {
  return RotationDistance(*this, other) <= angle_tol_rad && TranslationDistance(*this, other) <= trans_tol_mm;
}

Eigen::Matrix3d OrthonormaliseRotation(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) throw std::invalid_argument("rotation matrix has non-finite entries");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) {
    if (m.determinant() < 0) throw std::invalid_argument("matrix is a reflection, not a rotation");
    U.col(2) *= -1;  // nearly singular input: choose the proper rotation
  }
  return U * V.transpose();
}

Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double s) {
  Rigid3 out;
  out.rotation = a.rotation.slerp(s, b.rotation).normalized();
  out.translation = (1.0 - s) * a.translation + s * b.translation;
  return out;
}

Rigid3 InterpolateScrew(const Rigid3& a, const Rigid3& b, double s) {
  return a * Rigid3::Exp(s * (a.Inverse() * b).Log());
}

double RotationDistance(const Rigid3& a, const Rigid3& b) {
  return QuaternionLog(a.rotation.conjugate() * b.rotation).norm();
}

double TranslationDistance(const Rigid3& a, const Rigid3& b) { return (a.translation - b.translation).norm(); }

}  // namespace twinlabel
