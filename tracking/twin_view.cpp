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
  cv::Mat unused;
  cv::convertMaps(raw_to_raster_x_, raw_to_raster_y_, raw_to_raster_nearest_, unused, CV_16SC2, true);
  map_tiles_x_ = (rw + kMapTile - 1) / kMapTile;
  map_tiles_y_ = (rh + kMapTile - 1) / kMapTile;
  map_tiles_.assign(static_cast<size_t>(map_tiles_x_) * map_tiles_y_, MapTile{1, 0, 1, 0});
  for (int v = 0; v < rh; ++v) {
    for (int u = 0; u < rw; ++u) {
      const float x = raw_to_raster_x_.at<float>(v, u), y = raw_to_raster_y_.at<float>(v, u);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      MapTile& t = map_tiles_[static_cast<size_t>(v / kMapTile) * map_tiles_x_ + u / kMapTile];
      if (t.x0 > t.x1) {
        t = MapTile{x, x, y, y};
      } else {
        t.x0 = std::min(t.x0, x), t.x1 = std::max(t.x1, x), t.y0 = std::min(t.y0, y), t.y1 = std::max(t.y1, y);
      }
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
  cv::Mat mask;
  FeatureMaskInto(&mask);
  return mask;
}

void TwinView::FeatureMaskInto(cv::Mat* mask, cv::Rect* box) const {
  if (!rendered_) throw std::logic_error("TwinView::FeatureMask before Render");
  const int rw = raster_camera_.width, rh = raster_camera_.height;
  pinhole_mask_.create(rh, rw, CV_8U);
  int min_x = rw, max_x = -1, min_y = rh, max_y = -1;  // the covered pixels' bounding box
  for (int y = 0; y < rh; ++y) {
    const int16_t* ids = raster_.structure_id.data() + static_cast<size_t>(y) * rw;
    uint8_t* out = pinhole_mask_.ptr<uint8_t>(y);
    int first = -1, last = -1;
    for (int x = 0; x < rw; ++x) {
      const bool on = ids[x] >= 0;
      out[x] = on ? 255 : 0;
      if (on) last = x, first = first < 0 ? x : first;
    }
    if (first >= 0) min_x = std::min(min_x, first), max_x = std::max(max_x, last), min_y = std::min(min_y, y), max_y = y;
  }
  // The raw tiles whose map reaches the box (nearest-pixel lookup: within a pixel of it); outside them the
  // remap gives 0.
  cv::Rect tiles;
  for (int ty = 0; ty < map_tiles_y_ && max_x >= 0; ++ty)
    for (int tx = 0; tx < map_tiles_x_; ++tx) {
      const MapTile& t = map_tiles_[static_cast<size_t>(ty) * map_tiles_x_ + tx];
      if (t.x0 > t.x1 || t.x1 < min_x - 1 || t.x0 > max_x + 1 || t.y1 < min_y - 1 || t.y0 > max_y + 1) continue;
      tiles |= cv::Rect(tx * kMapTile, ty * kMapTile, kMapTile, kMapTile);
    }
  tiles &= cv::Rect(0, 0, rw, rh);
  // At raster_scale 1 the raw mask is the video's size: made in *mask directly.
  const bool full_size = rw == camera_.width && rh == camera_.height;
  cv::Mat& raw_small = full_size ? *mask : raw_small_;
  raw_small.create(rh, rw, CV_8U);
  raw_small.setTo(0);
  if (!tiles.empty()) {
    cv::Mat part = raw_small(tiles);
    cv::remap(pinhole_mask_, part, raw_to_raster_nearest_(tiles), cv::noArray(), cv::INTER_NEAREST,
              cv::BORDER_CONSTANT, 0);
  }
  const int erode = static_cast<int>(std::lround(options_.erode_px * options_.raster_scale));
  if (erode > 0) {
    cv::erode(raw_small, raw_small,
              cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * erode + 1, 2 * erode + 1)));
  }
  if (box) *box = tiles;
  if (!full_size) {
    cv::resize(raw_small, *mask, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_NEAREST);
    if (box) *box = cv::Rect(0, 0, mask->cols, mask->rows);  // (not worth scaling)
  }
  cv::Mat& full = *mask;
  if (options_.image_margin_px > 0) {
    const int m = options_.image_margin_px;
    full.rowRange(0, std::min(m, full.rows)).setTo(0);
    full.rowRange(std::max(0, full.rows - m), full.rows).setTo(0);
    full.colRange(0, std::min(m, full.cols)).setTo(0);
    full.colRange(std::max(0, full.cols - m), full.cols).setTo(0);
  }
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
