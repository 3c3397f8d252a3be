#include "tracking/twin_view.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twinlabel {

bool TwinViewOptions::Check() const {
  return raster_scale > 0.05 && raster_scale <= 1.0 && erode_px >= 0 && image_margin_px >= 0 &&
         depth_tolerance_mm >= 0 && depth_tolerance_ratio >= 0;
}

TwinView::TwinView(const CameraModel& camera, const PatientTwin& twin, const TwinViewOptions& options)
    : camera_(camera), pinhole_(camera.WithoutDistortion()), twin_(twin), options_(options) {
  if (!options_.Check()) throw std::invalid_argument("TwinView: invalid TwinViewOptions");
  const int rw = std::max(1, static_cast<int>(std::lround(camera.width * options.raster_scale)));
  const int rh = std::max(1, static_cast<int>(std::lround(camera.height * options.raster_scale)));
  const double sx = static_cast<double>(rw) / camera.width;
  const double sy = static_cast<double>(rh) / camera.height;
  raster_camera_ = pinhole_.Scaled(sx, sy);
  raster_camera_.width = rw;
  raster_camera_.height = rh;
  raster_options_.structures = options.structures;
  // Map from raw geometry (at raster resolution) to raster pixel coordinates, through the lens model.
  raw_to_raster_x_.create(rh, rw, CV_32F);
  raw_to_raster_y_.create(rh, rw, CV_32F);
  for (int v = 0; v < rh; ++v) {
    for (int u = 0; u < rw; ++u) {
      const Eigen::Vector2d raw((u + 0.5) / sx - 0.5, (v + 0.5) / sy - 0.5);
      const Eigen::Vector2d pin = camera_.HasDistortion() ? camera_.UndistortPixel(raw) : raw;
      raw_to_raster_x_.at<float>(v, u) = static_cast<float>((pin.x() + 0.5) * sx - 0.5);
      raw_to_raster_y_.at<float>(v, u) = static_cast<float>((pin.y() + 0.5) * sy - 0.5);
    }
  }
  size_t total = twin.NumVertices();
  const size_t stride = std::max<size_t>(1, total / 512);
  size_t k = 0;
  for (const TwinStructure& s : twin.structures) {
    if (!s.visible) continue;
    for (const Eigen::Vector3f& p : s.mesh.positions) {
      if (k++ % stride == 0) samples_.push_back(p.cast<double>());
    }
  }
}

void TwinView::Render(const Rigid3& cam_from_twin) {
  pose_ = cam_from_twin;
  // Into the last rendering's buffers: a fresh image per refresh cost more in page faults than the scan itself.
  RasterizeInto(raster_camera_, cam_from_twin, twin_, raster_options_, &raster_);
  if (raster_options_.cull_backfaces && raster_.stats.faces_clipped + raster_.stats.faces_behind > 0) {
    RasterOptions both_sides = raster_options_;
    both_sides.cull_backfaces = false;
    RasterizeInto(raster_camera_, cam_from_twin, twin_, both_sides, &raster_);
  }
  rendered_ = true;
}

bool TwinView::EnableBackfaceCulling() {
  bool closed = true;
  for (size_t i = 0; i < twin_.structures.size() && closed; ++i) {
    const bool drawn = options_.structures.empty()
                           ? twin_.structures[i].visible
                           : std::find(options_.structures.begin(), options_.structures.end(), static_cast<int>(i)) !=
                                 options_.structures.end();
    if (drawn) closed = twin_.structures[i].mesh.IsClosedOutward();
  }
  raster_options_.cull_backfaces = closed;
  return closed;
}

double TwinView::CoveredPixels() const {
  if (!rendered_) return 0.0;
  const double s2 = static_cast<double>(camera_.width) * camera_.height /
                    (static_cast<double>(raster_camera_.width) * raster_camera_.height);
  return static_cast<double>(raster_.CountPixels()) * s2;
}

cv::Mat TwinView::FeatureMask() const {
  if (!rendered_) throw std::logic_error("TwinView::FeatureMask before Render");
  const int rw = raster_camera_.width, rh = raster_camera_.height;
  std::vector<uint8_t> mask = raster_.Mask();
  cv::Mat pinhole_mask(rh, rw, CV_8U, mask.data());
  cv::Mat raw_small;
  cv::remap(pinhole_mask, raw_small, raw_to_raster_x_, raw_to_raster_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  const int erode = static_cast<int>(std::lround(options_.erode_px * options_.raster_scale));
  if (erode > 0) {
    cv::erode(raw_small, raw_small,
              cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * erode + 1, 2 * erode + 1)));
  }
  cv::Mat full;
  cv::resize(raw_small, full, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_NEAREST);
  if (options_.image_margin_px > 0) {
    const int m = options_.image_margin_px;
    full.rowRange(0, std::min(m, full.rows)).setTo(0);
    full.rowRange(std::max(0, full.rows - m), full.rows).setTo(0);
    full.colRange(0, std::min(m, full.cols)).setTo(0);
    full.colRange(std::max(0, full.cols - m), full.cols).setTo(0);
  }
  return full;
}

std::optional<Eigen::Vector3d> TwinView::Lift(const cv::Point2f& raw_pixel) const {
  if (auto s = LiftSurface(raw_pixel)) return s->p_in_twin;
  return std::nullopt;
}

std::optional<TwinView::SurfacePoint> TwinView::LiftSurface(const cv::Point2f& raw_pixel) const {
  if (!rendered_) throw std::logic_error("TwinView::Lift before Render");
  const Eigen::Vector2d raw(raw_pixel.x, raw_pixel.y);
  const Eigen::Vector2d pin = camera_.HasDistortion() ? camera_.UndistortPixel(raw) : raw;
  const double sx = static_cast<double>(raster_camera_.width) / camera_.width;
  const double sy = static_cast<double>(raster_camera_.height) / camera_.height;
  const int rx = static_cast<int>(std::lround((pin.x() + 0.5) * sx - 0.5));
  const int ry = static_cast<int>(std::lround((pin.y() + 0.5) * sy - 0.5));
  if (rx < 0 || ry < 0 || rx >= raster_.width || ry >= raster_.height || !raster_.Covered(rx, ry)) return std::nullopt;
  const size_t at = static_cast<size_t>(ry) * raster_.width + rx;
  const TriangleMesh& mesh = twin_.structures[static_cast<size_t>(raster_.structure_id[at])].mesh;
  const auto& face = mesh.faces[static_cast<size_t>(raster_.face_id[at])];
  const Eigen::Vector3d v0 = pose_ * mesh.positions[face[0]].cast<double>();
  const Eigen::Vector3d v1 = pose_ * mesh.positions[face[1]].cast<double>();
  const Eigen::Vector3d v2 = pose_ * mesh.positions[face[2]].cast<double>();
  const Eigen::Vector3d ray((pin.x() - pinhole_.cx) / pinhole_.fx, (pin.y() - pinhole_.cy) / pinhole_.fy, 1.0);
  const Eigen::Vector3d n = (v1 - v0).cross(v2 - v0);
  const double denom = n.dot(ray);
  if (std::abs(denom) < 1e-12 * n.norm()) return std::nullopt;
  const double t = n.dot(v0) / denom;
  if (!(t > 0)) return std::nullopt;
  const Eigen::Vector3d p_in_cam = t * ray;
  // The rendered face may be a neighbour of the true one at reduced resolution; its plane is then still close.
  // Reject intersections far outside the face (grazing planes) and fall back to the rendered depth.
  const double rendered_z = raster_.depth[at];
  if (std::abs(p_in_cam.z() - rendered_z) > 2.0 * (options_.depth_tolerance_mm + options_.depth_tolerance_ratio * rendered_z)) {
    return std::nullopt;
  }
  const Rigid3 twin_from_cam = pose_.Inverse();
  return SurfacePoint{twin_from_cam * p_in_cam, (twin_from_cam.rotation * n).normalized()};
}

bool TwinView::Visible(const Eigen::Vector3d& p_in_twin) const {
  if (!rendered_) throw std::logic_error("TwinView::Visible before Render");
  const Eigen::Vector3d p = pose_ * p_in_twin;
  if (!(p.z() > 0)) return false;
  const Eigen::Vector2d px = raster_camera_.ProjectPinhole(p);
  const int rx = static_cast<int>(std::lround(px.x()));
  const int ry = static_cast<int>(std::lround(px.y()));
  if (rx < 0 || ry < 0 || rx >= raster_.width || ry >= raster_.height) return false;
  const float depth = raster_.depth[static_cast<size_t>(ry) * raster_.width + rx];
  if (!std::isfinite(depth)) return false;
  return p.z() <= depth + options_.depth_tolerance_mm + options_.depth_tolerance_ratio * p.z();
}

double TwinView::InViewFraction(const Rigid3& cam_from_twin) const {
  if (samples_.empty()) return 0.0;
  int inside = 0;
  for (const Eigen::Vector3d& s : samples_) {
    const Eigen::Vector3d p = cam_from_twin * s;
    if (!(p.z() > 0)) continue;
    const Eigen::Vector2d px = camera_.Project(p);
    if (px.x() >= -0.5 && px.y() >= -0.5 && px.x() < camera_.width - 0.5 && px.y() < camera_.height - 0.5) ++inside;
  }
  return static_cast<double>(inside) / static_cast<double>(samples_.size());
}

}  // namespace twinlabel
