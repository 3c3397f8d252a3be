#include "session/twin_view.h"

#include <algorithm>
#include <cmath>

#include "tracking/canonical_frame.h"

namespace twinlabel {
namespace {

void AppendStructure(const TwinStructure& st, size_t stride, size_t& counter, std::vector<Eigen::Vector3d>& out) {
  for (const auto& p : st.mesh.positions) {
    if (counter++ % stride == 0) out.push_back(p.cast<double>());
  }
}

}  // namespace

std::vector<Eigen::Vector3d> TwinViewPoints(const PatientTwin& twin, size_t max_points) {
  bool any_visible = false;
  size_t total = 0;
  for (const auto& st : twin.structures) any_visible |= st.visible && !st.mesh.positions.empty();
  for (const auto& st : twin.structures)
    if (st.visible || !any_visible) total += st.mesh.positions.size();
  const size_t stride = std::max<size_t>(1, (total + std::max<size_t>(max_points, 1) - 1) / std::max<size_t>(max_points, 1));
  std::vector<Eigen::Vector3d> out;
  out.reserve(total / stride + 1);
  size_t counter = 0;
  for (const auto& st : twin.structures)
    if (st.visible || !any_visible) AppendStructure(st, stride, counter, out);
  return out;
}

ImageBox ProjectedBox(const std::vector<Eigen::Vector3d>& points_in_twin, const Rigid3& cam_from_twin,
                      const CameraModel& pinhole) {
  ImageBox box;
  if (points_in_twin.empty()) return box;
  box.min = Eigen::Vector2d::Constant(1e300);
  box.max = Eigen::Vector2d::Constant(-1e300);
  for (const auto& p : points_in_twin) {
    const Eigen::Vector3d q = cam_from_twin * p;
    if (!(q.z() > 0)) return ImageBox();
    const Eigen::Vector2d px(pinhole.fx * q.x() / q.z() + pinhole.cx, pinhole.fy * q.y() / q.z() + pinhole.cy);
    box.min = box.min.cwiseMin(px);
    box.max = box.max.cwiseMax(px);
  }
  box.valid = true;
  return box;
}

StatusOr<FitTwinResult> FitPoints(const std::vector<Eigen::Vector3d>& points_in_twin,
                                  const Eigen::Quaterniond& cam_from_twin_rotation, const CameraModel& pinhole,
                                  const FitTwinOptions& options) {
  if (!options.Check()) return Status::Error("fit: invalid options");
  if (points_in_twin.empty()) return Status::Error("fit: the twin has no vertices");
  if (pinhole.width <= 0 || pinhole.height <= 0) return Status::Error("fit: the camera has no image size");
  const Eigen::Quaterniond R = cam_from_twin_rotation.normalized();
  // The rotated points' box centre and radius (camera orientation, twin origin).
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& p : points_in_twin) {
    const Eigen::Vector3d q = R * p;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d c = 0.5 * (lo + hi);
  double radius = 0;
  for (const auto& p : points_in_twin) radius = std::max(radius, (R * p - c).norm());
  radius = std::max(radius, 1e-3);
  const double W = pinhole.width, H = pinhole.height;
  const Eigen::Vector2d image_centre((W - 1) * 0.5, (H - 1) * 0.5);
  const double f = std::min(pinhole.fx, pinhole.fy);
  const double min_z = radius + options.min_depth_mm;
  double z = std::max(min_z, f * 2.0 * radius / (options.fill * std::min(W, H)));
  // Where the box centre sits in the camera: on the ray through the image centre at depth z.
  Eigen::Vector3d P((image_centre.x() - pinhole.cx) / pinhole.fx * z, (image_centre.y() - pinhole.cy) / pinhole.fy * z,
                    z);
  FitTwinResult result;
  for (int it = 0; it < options.max_iterations; ++it) {
    result.iterations = it + 1;
    const Rigid3 pose(R, P - c);
    const ImageBox box = ProjectedBox(points_in_twin, pose, pinhole);
    if (!box.valid) {  // cannot happen with z >= radius + min depth; kept as a guard
      P *= 2.0;
      continue;
    }
    const double s = std::max(box.Size().x() / (options.fill * W), box.Size().y() / (options.fill * H));
    const Eigen::Vector2d off = box.Center() - image_centre;
    result.cam_from_twin = pose;
    result.box = box;
    result.achieved_fill = s * options.fill;
    if ((std::abs(s - 1.0) < options.tolerance && off.norm() < 0.5) || s < 1e-12) break;
    // Centre at the current depth, then scale the depth along the ray through the centre (keeps its pixel).
    P.x() -= off.x() * P.z() / pinhole.fx;
    P.y() -= off.y() * P.z() / pinhole.fy;
    const double z_new = std::max(min_z, P.z() * s);
    if (z_new == min_z && P.z() == min_z && off.norm() < 0.5) break;  // as close as allowed: stays smaller
    P *= z_new / P.z();
  }
  return result;
}

StatusOr<FitTwinResult> FitTwin(const PatientTwin& twin, const Eigen::Quaterniond& cam_from_twin_rotation,
                                const CameraModel& pinhole, const FitTwinOptions& options) {
  return FitPoints(TwinViewPoints(twin), cam_from_twin_rotation, pinhole, options);
}

const char* ViewPresetName(ViewPreset preset) {
  switch (preset) {
    case ViewPreset::kAnterior: return "anterior";
    case ViewPreset::kPosterior: return "posterior";
    case ViewPreset::kLateral: return "lateral";
    case ViewPreset::kMedial: return "medial";
    case ViewPreset::kSuperior: return "superior";
    case ViewPreset::kInferior: return "inferior";
  }
  return "?";
}

StatusOr<TwinViewFrame> ComputeTwinViewFrame(const PatientTwin& twin) {
  TwinViewFrame frame;
  if (twin.prototype_from_twin) {
    // The prototype frame: superior +x, lateral +y, anterior -z.
    const Eigen::Matrix3d twin_from_prototype = twin.prototype_from_twin->rotation.normalized().conjugate().toRotationMatrix();
    frame.superior = twin_from_prototype.col(0);
    frame.lateral = twin_from_prototype.col(1);
    frame.anterior = -twin_from_prototype.col(2);
    frame.anatomical = true;
    frame.source = "anatomical directions from the twin's prototype registration";
    return frame;
  }
  std::vector<Eigen::Vector3d> points;
  const int parenchyma = twin.FindRole(StructureRole::kParenchyma);
  if (parenchyma >= 0) {
    PatientTwin only;
    only.structures.push_back(twin.structures[static_cast<size_t>(parenchyma)]);
    only.structures.back().visible = true;
    points = TwinViewPoints(only);
  } else {
    points = TwinViewPoints(twin);
  }
  auto principal = ComputePrincipalFrame(points);
  if (!principal.ok()) return Status::Error("no view frame for this twin: " + principal.status().message());
  frame.superior = principal->axes.col(0);
  frame.lateral = principal->axes.col(1);
  frame.anterior = frame.lateral.cross(frame.superior);
  frame.anatomical = false;
  frame.source = "no prototype registration: principal axes of the " +
                 std::string(parenchyma >= 0 ? "parenchyma" : "twin") +
                 " ('superior' = long axis, 'lateral' = middle, 'anterior' = shortest; signs arbitrary)";
  return frame;
}

Eigen::Quaterniond PresetRotation(const TwinViewFrame& frame, ViewPreset preset) {
  // Viewing direction (camera +z) and image-up (camera -y), both in the twin frame.
  Eigen::Vector3d view, up;
  switch (preset) {
    case ViewPreset::kAnterior: view = -frame.anterior; up = frame.superior; break;
    case ViewPreset::kPosterior: view = frame.anterior; up = frame.superior; break;
    case ViewPreset::kLateral: view = -frame.lateral; up = frame.superior; break;
    case ViewPreset::kMedial: view = frame.lateral; up = frame.superior; break;
    case ViewPreset::kSuperior: view = -frame.superior; up = frame.anterior; break;
    case ViewPreset::kInferior: view = frame.superior; up = frame.anterior; break;
  }
  const Eigen::Vector3d z = view.normalized();
  const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d twin_from_cam;
  twin_from_cam << x, y, z;
  return Eigen::Quaterniond(twin_from_cam.transpose()).normalized();
}

double RotationDegreesPerPixel(double screen_diameter_px, double min_diameter_px) {
  return 180.0 / std::max({screen_diameter_px, min_diameter_px, 1.0});
}

Eigen::Quaterniond DragRotation(const Eigen::Vector2d& delta_px, double radians_per_px) {
  const double n = delta_px.norm();
  if (n < 1e-12) return Eigen::Quaterniond::Identity();
  // The surface facing the camera (at -z from the pivot) moves with the cursor: axis (dy, -dx, 0).
  const Eigen::Vector3d axis(delta_px.y() / n, -delta_px.x() / n, 0.0);
  return Eigen::Quaterniond(Eigen::AngleAxisd(n * radians_per_px, axis));
}

double RollAngle(const Eigen::Vector2d& center_px, const Eigen::Vector2d& from_px, const Eigen::Vector2d& to_px,
                 double fallback_radians_per_px, double min_radius_px) {
  const Eigen::Vector2d a = from_px - center_px, b = to_px - center_px;
  if (a.norm() < min_radius_px || b.norm() < min_radius_px) return (to_px.x() - from_px.x()) * fallback_radians_per_px;
  return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
}

Rigid3 RollAboutPivot(const Rigid3& cam_from_twin, double angle_rad, const Eigen::Vector3d& pivot_in_twin) {
  const Eigen::Vector3d pivot_in_cam = cam_from_twin * pivot_in_twin;
  const Eigen::Vector3d axis = pivot_in_cam.norm() > 1e-9 ? Eigen::Vector3d(pivot_in_cam.normalized())
                                                          : Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle_rad, axis));
  const Eigen::Quaterniond rotation = (q * cam_from_twin.rotation).normalized();
  return Rigid3(rotation, q * (cam_from_twin.translation - pivot_in_cam) + pivot_in_cam);
}

}  // namespace twinlabel
