#include "tracking/contour_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/rasterizer.h"

namespace twinlabel {
namespace {

// Largest raster the outline renders (pixels); the supersampling drops when a structure fills more.
constexpr double kMaxRasterPixels = 4e6;  // about 72 MB of raster buffers

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

// Distance from p to the nearest segment of a polyline (closed: the last point joins the first).
double PolylineDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line, bool closed) {
  if (line.size() == 1) return (p - line[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  const size_t n = line.size();
  const size_t segments = closed ? n : n - 1;
  for (size_t i = 0; i < segments; ++i) best = std::min(best, SegmentDistance(p, line[i], line[(i + 1) % n]));
  return best;
}

// Points every `step` px along a polyline, its vertices included; `keep(i, j)` says whether samples of segment
// i -> j count.
template <typename Keep>
std::vector<Eigen::Vector2d> Resample(const std::vector<Eigen::Vector2d>& line, bool closed, double step, Keep keep) {
  std::vector<Eigen::Vector2d> out;
  const size_t n = line.size();
  if (n == 1) return line;
  const size_t segments = closed ? n : n - 1;
  for (size_t i = 0; i < segments; ++i) {
    const size_t j = (i + 1) % n;
    if (!keep(i, j)) continue;
    const Eigen::Vector2d a = line[i], b = line[j];
    const int parts = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int k = 0; k < parts; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / parts));
  }
  if (!closed && keep(n - 2, n - 1)) out.push_back(line.back());
  return out;
}

double ShoelaceArea(const std::vector<cv::Point>& c) {
  double a = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const cv::Point& p = c[i];
    const cv::Point& q = c[(i + 1) % c.size()];
    a += static_cast<double>(p.x) * q.y - static_cast<double>(q.x) * p.y;
  }
  return 0.5 * a;
}

// The boundary of a traced pixel chain (centres of the region's rim pixels) moved half a pixel outward, lightly
// smoothed to take the staircase off: the line between the region's pixels and the outside.
std::vector<cv::Point2f> RimToBoundary(const std::vector<cv::Point>& chain) {
  const size_t n = chain.size();
  const double sign = ShoelaceArea(chain) >= 0 ? 1.0 : -1.0;
  std::vector<cv::Point2f> moved(n);
  for (size_t i = 0; i < n; ++i) {
    const cv::Point& prev = chain[(i + n - 1) % n];
    const cv::Point& next = chain[(i + 1) % n];
    Eigen::Vector2d t(next.x - prev.x, next.y - prev.y);
    Eigen::Vector2d p(chain[i].x, chain[i].y);
    if (t.norm() > 0) {
      const Eigen::Vector2d normal = sign * Eigen::Vector2d(t.y(), -t.x()).normalized();  // outward
      p += 0.5 * normal;
    }
    moved[i] = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  if (n < 5) return moved;
  std::vector<cv::Point2f> smooth(n);
  for (size_t i = 0; i < n; ++i)
    smooth[i] = 0.25f * moved[(i + n - 1) % n] + 0.5f * moved[i] + 0.25f * moved[(i + 1) % n];
  return smooth;
}

}  // namespace

StatusOr<std::vector<OutlinePolyline>> ProjectStructureOutline(const CameraModel& camera, const PatientTwin& twin,
                                                               int structure, const Rigid3& cam_from_twin,
                                                               const ContourMetricsOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour metric options");
  if (Status s = camera.Validate(); !s.ok()) return s;
  if (structure < 0 || structure >= static_cast<int>(twin.structures.size()))
    return Status::Error("structure index " + std::to_string(structure) + " is not in the twin");
  if (!cam_from_twin.IsValid()) return Status::Error("the pose has NaN/inf values or a non-unit rotation");
  const TriangleMesh& mesh = twin.structures[static_cast<size_t>(structure)].mesh;
  const CameraModel pinhole = camera.WithoutDistortion();
  constexpr double kNear = 1.0;  // mm, the rasterizer's default near plane

  // The pinhole-image box of the structure (with a margin), limited to a band around the image: barrel distortion
  // brings pinhole pixels beyond the image's edge into it.
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min, x_max = -x_min, y_max = -x_min;
  bool behind = false;
  for (const Eigen::Vector3f& v : mesh.positions) {
    const Eigen::Vector3d p = cam_from_twin * v.cast<double>();
    if (p.z() <= kNear) {
      behind = true;
      continue;
    }
    const Eigen::Vector2d u = pinhole.ProjectPinhole(p);
    x_min = std::min(x_min, u.x()), x_max = std::max(x_max, u.x());
    y_min = std::min(y_min, u.y()), y_max = std::max(y_max, u.y());
  }
  std::vector<OutlinePolyline> out;
  if (!std::isfinite(x_min)) return out;  // entirely behind the camera
  const double w = camera.width, h = camera.height;
  if (behind) x_min = -w, y_min = -h, x_max = 2 * w, y_max = 2 * h;  // crosses the near plane: anywhere
  const int x0 = static_cast<int>(std::floor(std::max(x_min, -w))) - 2;
  const int y0 = static_cast<int>(std::floor(std::max(y_min, -h))) - 2;
  const int x1 = static_cast<int>(std::ceil(std::min(x_max, 2 * w))) + 2;
  const int y1 = static_cast<int>(std::ceil(std::min(y_max, 2 * h))) + 2;
  if (x1 <= x0 || y1 <= y0 || x1 < -w || y1 < -h || x0 > 2 * w || y0 > 2 * h) return out;
  int s = options.supersample;
  while (s > 1 && static_cast<double>(x1 - x0) * (y1 - y0) * s * s > kMaxRasterPixels) --s;
  const CameraModel box = pinhole.Cropped(x0, y0, x1 - x0, y1 - y0).Scaled(s, s);

  RasterOptions raster_options;
  raster_options.structures = {structure};
  raster_options.near_mm = kNear;
  const RasterImage raster = Rasterize(box, cam_from_twin, twin, raster_options);
  // One empty pixel around the raster, so regions touching the box's edge are traced closed.
  cv::Mat mask(raster.height + 2, raster.width + 2, CV_8U, cv::Scalar(0));
  for (int y = 0; y < raster.height; ++y)
    for (int x = 0; x < raster.width; ++x)
      if (raster.Covered(x, y)) mask.at<uint8_t>(y + 1, x + 1) = 255;
  std::vector<std::vector<cv::Point>> chains;
  cv::findContours(mask, chains, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);

  std::vector<std::pair<double, OutlinePolyline>> sized;
  const double lo_x = -0.5, lo_y = -0.5, hi_x = w - 0.5, hi_y = h - 0.5;
  for (const std::vector<cv::Point>& chain : chains) {
    if (chain.size() < 3) continue;  // a speck of a few raster pixels
    std::vector<cv::Point2f> boundary = RimToBoundary(chain);
    std::vector<cv::Point2f> simple;
    cv::approxPolyDP(boundary, simple, 0.05, true);
    if (simple.size() < 3) continue;
    OutlinePolyline line;
    bool inside_somewhere = false;
    for (const cv::Point2f& q : simple) {
      // Raster pixel (pad removed) -> pinhole video pixel -> raw (distorted) video pixel.
      const double u = (q.x - 1 + 0.5) / s - 0.5 + x0, v = (q.y - 1 + 0.5) / s - 0.5 + y0;
      const Eigen::Vector2d xn((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy);
      const Eigen::Vector2d d = camera.HasDistortion() ? camera.Distort(xn) : xn;
      Eigen::Vector2d raw(camera.fx * d.x() + camera.cx, camera.fy * d.y() + camera.cy);
      if (!std::isfinite(raw.x()) || !std::isfinite(raw.y())) continue;
      raw.x() = std::clamp(raw.x(), lo_x, hi_x);
      raw.y() = std::clamp(raw.y(), lo_y, hi_y);
      const bool border = raw.x() < lo_x + options.border_px || raw.y() < lo_y + options.border_px ||
                          raw.x() > hi_x - options.border_px || raw.y() > hi_y - options.border_px;
      inside_somewhere = inside_somewhere || !border;
      line.points.push_back(raw);
      line.on_border.push_back(border);
    }
    if (!inside_somewhere || line.points.size() < 3) continue;  // outside the image
    double area = 0;
    for (size_t i = 0; i < line.points.size(); ++i) {
      const Eigen::Vector2d& p = line.points[i];
      const Eigen::Vector2d& q = line.points[(i + 1) % line.points.size()];
      area += p.x() * q.y() - q.x() * p.y();
    }
    sized.emplace_back(std::abs(0.5 * area), std::move(line));
  }
  std::stable_sort(sized.begin(), sized.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (auto& entry : sized) out.push_back(std::move(entry.second));
  return out;
}

StatusOr<ContourError> CompareContours(const std::vector<Eigen::Vector2d>& observed, bool closed,
                                       const std::vector<OutlinePolyline>& projected, double depth_mm,
                                       double focal_px, const ContourMetricsOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour metric options");
  if (observed.empty()) return Status::Error("the observed contour has no points");
  if (projected.empty()) return Status::Error("there is no projected outline to compare with");
  if (!(focal_px > 0)) return Status::Error("the focal length must be positive");
  ContourError e;
  e.symmetric = closed;
  e.depth_mm = depth_mm;
  const bool observed_closed = closed && observed.size() >= 3;
  const std::vector<Eigen::Vector2d> obs =
      Resample(observed, observed_closed, options.sample_step_px, [](size_t, size_t) { return true; });
  double sum = 0, worst = 0;
  for (const Eigen::Vector2d& p : obs) {
    double d = std::numeric_limits<double>::infinity();
    for (const OutlinePolyline& line : projected) d = std::min(d, PolylineDistance(p, line.points, true));
    sum += d;
    worst = std::max(worst, d);
  }
  e.observed_samples = static_cast<int>(obs.size());
  e.observed_to_projected_mean_px = sum / static_cast<double>(obs.size());
  e.mean_px = e.observed_to_projected_mean_px;
  e.hausdorff_px = worst;
  if (closed) {
    double back_sum = 0, back_worst = 0;
    int count = 0;
    for (const OutlinePolyline& line : projected) {
      const auto keep = [&line](size_t i, size_t j) { return !(line.on_border[i] && line.on_border[j]); };
      for (const Eigen::Vector2d& p : Resample(line.points, true, options.sample_step_px, keep)) {
        const double d = PolylineDistance(p, observed, observed_closed);
        back_sum += d;
        back_worst = std::max(back_worst, d);
        ++count;
      }
    }
    e.projected_samples = count;
    if (count > 0) {
      e.projected_to_observed_mean_px = back_sum / count;
      e.mean_px = 0.5 * (e.observed_to_projected_mean_px + e.projected_to_observed_mean_px);
      e.hausdorff_px = std::max(worst, back_worst);
    }
  }
  e.mean_mm = e.mean_px * depth_mm / focal_px;
  e.hausdorff_mm = e.hausdorff_px * depth_mm / focal_px;
  return e;
}

StatusOr<ContourError> ContourAlignmentError(const CameraModel& camera, const PatientTwin& twin,
                                             const std::string& structure, const Rigid3& cam_from_twin,
                                             const std::vector<Eigen::Vector2d>& observed, bool closed,
                                             const ContourMetricsOptions& options) {
  const int index = twin.FindName(structure);
  if (index < 0) {
    std::string names;
    for (const TwinStructure& s : twin.structures) names += (names.empty() ? "" : ", ") + s.name;
    return Status::Error("unknown structure '" + structure + "' (the twin has: " + names + ")");
  }
  const size_t needed = closed ? 3 : 2;
  if (observed.size() < needed)
    return Status::Error("the observed contour of '" + structure + "' has " + std::to_string(observed.size()) +
                         " points; a" + (closed ? " closed contour" : "n open polyline") + " needs " +
                         std::to_string(needed));
  for (const Eigen::Vector2d& p : observed)
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
      return Status::Error("the observed contour of '" + structure + "' has NaN/inf points");
  StatusOr<std::vector<OutlinePolyline>> outline =
      ProjectStructureOutline(camera, twin, index, cam_from_twin, options);
  if (!outline.ok()) return outline.status();
  if (outline->empty()) return Status::Error("structure '" + structure + "' is not in view at this pose");
  const TriangleMesh& mesh = twin.structures[static_cast<size_t>(index)].mesh;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& v : mesh.positions) centroid += v.cast<double>();
  centroid /= static_cast<double>(std::max<size_t>(1, mesh.positions.size()));
  const double depth = (cam_from_twin * centroid).z();
  return CompareContours(observed, closed, *outline, depth, 0.5 * (camera.fx + camera.fy), options);
}

}  // namespace twinlabel
