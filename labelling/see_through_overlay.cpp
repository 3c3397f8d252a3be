#include "labelling/see_through_overlay.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace twinlabel {
namespace {

cv::Scalar Bgr(const Eigen::Vector3f& rgb) { return cv::Scalar(rgb.z() * 255.0, rgb.y() * 255.0, rgb.x() * 255.0); }

}  // namespace

StatusOr<std::map<std::string, float>> ParseOpacityOverrides(const std::string& text) {
  std::map<std::string, float> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      return Status::Error("opacity '" + item + "' is not STRUCTURE=A (A from 0 to 1)");
    const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
    char* end = nullptr;
    const double a = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || !(a >= 0.0 && a <= 1.0))
      return Status::Error("opacity of '" + name + "' must be a number from 0 to 1, not '" + value + "'");
    out[name] = static_cast<float>(a);
  }
  return out;
}

StatusOr<PatientTwin> TwinWithOpacities(const PatientTwin& twin, const std::map<std::string, float>& overrides) {
  PatientTwin out = twin;
  for (const auto& entry : overrides) {
    const int i = out.FindName(entry.first);
    if (i < 0) return Status::Error("the twin has no structure '" + entry.first + "' (in the opacities)");
    out.structures[static_cast<size_t>(i)].opacity = entry.second;
  }
  return out;
}

std::vector<int> SeeThroughOrder(const PatientTwin& twin, const std::vector<int>& structures) {
  std::vector<int> chosen = structures;
  if (chosen.empty())
    for (int i = 0; i < static_cast<int>(twin.structures.size()); ++i)
      if (twin.structures[static_cast<size_t>(i)].visible) chosen.push_back(i);
  std::stable_sort(chosen.begin(), chosen.end(), [&twin](int a, int b) {
    const bool pa = twin.structures[static_cast<size_t>(a)].role == StructureRole::kParenchyma;
    const bool pb = twin.structures[static_cast<size_t>(b)].role == StructureRole::kParenchyma;
    return pa && !pb;
  });
  return chosen;
}

void CompositeSeeThrough(const CameraModel& pinhole, const Rigid3& cam_from_twin, const PatientTwin& twin,
                         const std::vector<int>& order, const OverlayStyle& style, RasterImage* raster, cv::Mat& bgr) {
  RasterOptions options;
  for (int index : order) {
    if (twin.structures[static_cast<size_t>(index)].opacity <= 0.f) continue;
    options.structures = {index};
    RasterizeInto(pinhole, cam_from_twin, twin, options, raster);
    CompositeOverlay(*raster, twin, style, bgr);
  }
}

void DrawObservedContours(const std::vector<ObservedContour>& contours, const CameraModel& camera,
                          const PatientTwin& twin, cv::Mat& bgr) {
  for (const ObservedContour& c : contours) {
    std::vector<cv::Point> line;
    for (const Eigen::Vector2d& p : c.points_px) {
      const Eigen::Vector2d u = camera.HasDistortion() ? camera.UndistortPixel(p) : p;
      if (!std::isfinite(u.x()) || !std::isfinite(u.y())) continue;
      line.emplace_back(static_cast<int>(std::lround(u.x())), static_cast<int>(std::lround(u.y())));
    }
    if (line.size() < 2) continue;
    const int i = twin.FindName(c.structure);
    const cv::Scalar colour = i >= 0 ? Bgr(twin.structures[static_cast<size_t>(i)].color) : cv::Scalar(255, 255, 255);
    cv::polylines(bgr, line, c.closed, cv::Scalar(20, 20, 20), 3, cv::LINE_AA);
    cv::polylines(bgr, line, c.closed, colour, 1, cv::LINE_AA);
  }
}

void DrawLegend(const PatientTwin& twin, const std::vector<int>& order, cv::Mat& bgr) {
  if (order.empty()) return;
  const double scale = std::max(0.3, bgr.rows / 1100.0);
  const int line_h = static_cast<int>(18 * scale / 0.5), box = line_h - 6;
  int width = 0;
  std::vector<std::string> labels;
  for (int i : order) {
    const TwinStructure& s = twin.structures[static_cast<size_t>(i)];
    char buf[128];
    std::snprintf(buf, sizeof buf, "%s %.0f%%", s.name.c_str(), 100.0 * s.opacity);
    labels.emplace_back(buf);
    int base = 0;
    width = std::max(width, cv::getTextSize(labels.back(), cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width);
  }
  const int w = std::min(bgr.cols, width + box + 16), h = std::min(bgr.rows, line_h * static_cast<int>(order.size()) + 8);
  const cv::Rect area(bgr.cols - w, bgr.rows - h, w, h);
  cv::Mat roi = bgr(area);
  roi *= 0.4;
  for (size_t k = 0; k < order.size(); ++k) {
    const int y = area.y + 4 + line_h * static_cast<int>(k);
    cv::rectangle(bgr, cv::Rect(area.x + 4, y + 3, box, box),
                  Bgr(twin.structures[static_cast<size_t>(order[k])].color), cv::FILLED);
    cv::putText(bgr, labels[k], {area.x + box + 10, y + line_h - 4}, cv::FONT_HERSHEY_SIMPLEX, scale,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

}  // namespace twinlabel
