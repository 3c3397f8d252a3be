#include "session/roi_drawing.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twinlabel {

void BeginRoi(RoiState& roi, int64_t sequence_id) {
  roi = RoiState();
  roi.drawing = true;
  roi.sequence_id = sequence_id;
}

void AddRoiVertex(RoiState& roi, const Eigen::Vector2d& raw_px, double close_radius_px) {
  if (!roi.drawing || !raw_px.allFinite()) return;
  if (roi.vertices.size() >= 3 && (raw_px - roi.vertices.front()).norm() <= close_radius_px) {
    CloseRoi(roi);
    return;
  }
  roi.vertices.push_back(raw_px);
}

bool CloseRoi(RoiState& roi) {
  if (roi.vertices.size() < 3) return false;
  roi.closed = true;
  roi.drawing = false;
  roi.use = true;
  return true;
}

void UndoRoiVertex(RoiState& roi) {
  if (roi.drawing && !roi.vertices.empty()) roi.vertices.pop_back();
}

void ClearRoi(RoiState& roi) { roi = RoiState(); }

bool RoiApplies(const RoiState& roi, int64_t sequence_id) {
  return roi.closed && roi.use && roi.sequence_id == sequence_id && roi.vertices.size() >= 3;
}

cv::Mat RoiMask(const RoiState& roi, int width, int height) {
  if (!roi.closed || roi.vertices.size() < 3 || width <= 0 || height <= 0) return {};
  cv::Mat mask(height, width, CV_8U, cv::Scalar(0));
  // fillPoly takes integer vertices; 8 fractional bits keep the sub-pixel clicks (pixel centres at integers).
  constexpr int kShift = 8;
  std::vector<cv::Point> pts;
  for (const auto& v : roi.vertices)
    pts.emplace_back(static_cast<int>(std::lround(v.x() * (1 << kShift))), static_cast<int>(std::lround(v.y() * (1 << kShift))));
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_8, kShift);
  return mask;
}

double RoiAreaPx(const RoiState& roi) {
  if (!roi.closed || roi.vertices.size() < 3) return 0;
  double twice = 0;
  for (size_t i = 0; i < roi.vertices.size(); ++i) {
    const Eigen::Vector2d& a = roi.vertices[i];
    const Eigen::Vector2d& b = roi.vertices[(i + 1) % roi.vertices.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return std::abs(twice) / 2;
}

Eigen::Vector2d RawFromPinholePixel(const CameraModel& camera, const Eigen::Vector2d& pinhole_px) {
  if (!camera.HasDistortion()) return pinhole_px;
  const Eigen::Matrix3d K = camera.K();
  const double y = (pinhole_px.y() - K(1, 2)) / K(1, 1);
  const Eigen::Vector3d ray((pinhole_px.x() - K(0, 2) - K(0, 1) * y) / K(0, 0), y, 1.0);
  return camera.Project(ray);
}

}  // namespace twinlabel
