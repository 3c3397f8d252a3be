#pragma once
// Rigid transforms in 3D. Named target_from_source: p_in_cam = cam_from_twin * p_in_twin. Translation in mm.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace twinlabel {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// A rigid transform stored as a unit quaternion and a translation (mm).
struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3() = default;
  // The quaternion is normalised; a zero quaternion throws.
  Rigid3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);
  Rigid3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

  static Rigid3 Identity() { return Rigid3(); }

  // c_from_a = c_from_b * b_from_a.
  Rigid3 operator*(const Rigid3& b_from_a) const;
  // Applies the transform to a point: p_in_target = target_from_source * p_in_source.
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Rigid3 Inverse() const;

  Eigen::Matrix3d RotationMatrix() const { return rotation.toRotationMatrix(); }
  // Homogeneous 4x4 [R t; 0 1].
  Eigen::Matrix4d ToMatrix4() const;
  // From a 4x4 whose upper-left block is a rotation (it is re-orthonormalised by SVD; a reflection throws).
  static Rigid3 FromMatrix4(const Eigen::Matrix4d& m);
  // Row-major 3x3 rotation, as in pose-track JSON and BOP's cam_R_m2c.
  std::array<double, 9> RotationRowMajor() const;
  static Rigid3 FromRowMajor(const std::array<double, 9>& r, const Eigen::Vector3d& t);

  // se(3) exponential and logarithm. Tangent order: (rho_x, rho_y, rho_z, omega_x, omega_y, omega_z),
  // rho the translational part (mm), omega the rotation vector (rad). Exp(Log(T)) == T.
  static Rigid3 Exp(const Vector6d& xi);
  Vector6d Log() const;

  // True when every component is finite and the quaternion has unit norm (within 1e-6).
  bool IsValid() const;
  bool IsApprox(const Rigid3& other, double angle_tol_rad = 1e-9, double trans_tol_mm = 1e-9) const;
};

// Rotation matrix closest to m in the Frobenius norm (SVD); det(+1) enforced.
Eigen::Matrix3d OrthonormaliseRotation(const Eigen::Matrix3d& m);

// Interpolation at s in [0,1] between a (s=0) and b (s=1): slerp for rotation, linear for translation.
// This is the interpolation used for poses in the camera frame (tracking fusion, gap filling).
Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double s);
// Geodesic (screw-motion) interpolation on SE(3): a * Exp(s * Log(a^-1 * b)).
Rigid3 InterpolateScrew(const Rigid3& a, const Rigid3& b, double s);

// Rotation angle (rad, in [0, pi]) of a^-1 * b.
double RotationDistance(const Rigid3& a, const Rigid3& b);
// Euclidean distance between the translations (mm).
double TranslationDistance(const Rigid3& a, const Rigid3& b);

}  // namespace twinlabel
