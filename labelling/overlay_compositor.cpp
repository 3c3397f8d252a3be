#include "labelling/overlay_compositor.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace twinlabel {

void CompositeOverlay(const RasterImage& raster, const PatientTwin& twin, const OverlayStyle& style, cv::Mat& bgr) {
  if (bgr.type() != CV_8UC3 || bgr.cols != raster.width || bgr.rows != raster.height)
    throw std::invalid_argument("CompositeOverlay: frame and raster sizes differ or frame is not 8-bit BGR");
  const int w = raster.width, h = raster.height;
  if (style.fill) {
    for (int y = 0; y < h; ++y) {
      cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
      for (int x = 0; x < w; ++x) {
        const int sid = raster.structure_id[static_cast<size_t>(y) * w + x];
        if (sid < 0) continue;
        const TwinStructure& s = twin.structures[sid];
        const float a = std::clamp(s.opacity * style.opacity_scale, 0.f, 1.f) * 0.6f;
        const float c[3] = {s.color.z() * 255.f, s.color.y() * 255.f, s.color.x() * 255.f};
        for (int k = 0; k < 3; ++k) row[x][k] = cv::saturate_cast<uint8_t>((1 - a) * row[x][k] + a * c[k]);
      }
    }
  }
  if (style.contour) {
    // A pixel is on a contour when a 4-neighbour belongs to another structure (or to nothing).
    cv::Mat edges(h, w, CV_16SC1, cv::Scalar(-1));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int sid = raster.structure_id[static_cast<size_t>(y) * w + x];
        if (sid < 0) continue;
        auto other = [&](int xx, int yy) {
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) return false;
          return raster.structure_id[static_cast<size_t>(yy) * w + xx] != sid;
        };
        if (other(x - 1, y) || other(x + 1, y) || other(x, y - 1) || other(x, y + 1)) edges.at<int16_t>(y, x) = static_cast<int16_t>(sid);
      }
    const int r = std::max(0, style.contour_px - 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int sid = edges.at<int16_t>(y, x);
        if (sid < 0) continue;
        const Eigen::Vector3f& c = twin.structures[sid].color;
        const cv::Scalar colour(std::min(255.f, c.z() * 255.f + 60), std::min(255.f, c.y() * 255.f + 60),
                                std::min(255.f, c.x() * 255.f + 60));
        if (r == 0) {
          bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(colour[0], colour[1], colour[2]);
        } else {
          cv::circle(bgr, {x, y}, r, colour, cv::FILLED, cv::LINE_8);
        }
      }
  }
}

void DrawCaption(cv::Mat& bgr, const std::vector<std::string>& lines, const std::string& banner) {
  const double scale = std::max(0.35, bgr.rows / 900.0);
  const int line_h = static_cast<int>(22 * scale / 0.6);
  int width = 0;
  for (const std::string& l : lines) {
    int base = 0;
    width = std::max(width, cv::getTextSize(l, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width);
  }
  if (!lines.empty()) {
    cv::Mat roi = bgr(cv::Rect(0, 0, std::min(bgr.cols, width + 12), std::min(bgr.rows, line_h * static_cast<int>(lines.size()) + 8)));
    roi *= 0.4;
    for (size_t i = 0; i < lines.size(); ++i)
      cv::putText(bgr, lines[i], {6, line_h * static_cast<int>(i + 1)}, cv::FONT_HERSHEY_SIMPLEX, scale,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  if (!banner.empty()) {
    const int bh = line_h + 8;
    cv::rectangle(bgr, cv::Rect(0, bgr.rows - bh, bgr.cols, bh), cv::Scalar(0, 0, 200), cv::FILLED);
    cv::putText(bgr, banner, {6, bgr.rows - 8}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

}  // namespace twinlabel
