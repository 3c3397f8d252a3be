#include "ui/residual_view.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/camera_model.h"
#include "core/rasterizer.h"
#include "core/twin.h"

namespace twinlabel::ui {

cv::Mat RenderOrbitView(const TriangleMesh& mesh, const OrbitView& view, int width, int height) {
  cv::Mat out(height, width, CV_8UC4, cv::Scalar(40, 36, 34, 255));
  if (mesh.NumFaces() == 0 || width < 8 || height < 8) return out;
  Eigen::Vector3d lo = mesh.positions.front().cast<double>(), hi = lo;
  for (const auto& p : mesh.positions) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double radius = std::max(1e-3, 0.5 * (hi - lo).norm());
  constexpr double kFovDeg = 35.0;
  const double half_fov = 0.5 * kFovDeg * M_PI / 180.0;
  const double distance = radius / std::sin(half_fov) / std::max(0.1, view.zoom);

  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 0.5 * std::min(width, height) / std::tan(half_fov);
  camera.cx = 0.5 * (width - 1);
  camera.cy = 0.5 * (height - 1);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(view.pitch_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(view.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  const Rigid3 cam_from_mesh(R, Eigen::Vector3d(0, 0, distance) - R * centre);

  PatientTwin twin;
  TwinStructure structure;
  structure.name = "view";
  structure.mesh = mesh;
  structure.color = Eigen::Vector3f(0.75f, 0.75f, 0.75f);
  twin.structures.push_back(std::move(structure));
  RasterOptions options;
  options.want_color = true;
  options.ambient = 0.35f;
  options.near_mm = std::max(1e-3, 0.01 * distance);
  const RasterImage image = Rasterize(camera, cam_from_mesh, twin, options);
  for (int y = 0; y < height; ++y) {
    cv::Vec4b* row = out.ptr<cv::Vec4b>(y);
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      if (image.structure_id[i] < 0) continue;
      row[x] = cv::Vec4b(image.color_rgb[3 * i + 2], image.color_rgb[3 * i + 1], image.color_rgb[3 * i], 255);
    }
  }
  return out;
}

void OrbitByDrag(OrbitView& view, float dx, float dy) {
  view.yaw_deg = std::fmod(view.yaw_deg + 0.5 * dx, 360.0);
  view.pitch_deg = std::clamp(view.pitch_deg + 0.5 * dy, -89.0, 89.0);
}

}  // namespace twinlabel::ui
