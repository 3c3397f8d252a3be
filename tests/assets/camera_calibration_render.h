#pragma once
// Test helper: renders a chessboard or ChArUco board seen by a known camera (pinhole + OpenCV distortion) from a
// known pose, by casting each pixel's ray onto the board plane (2 x 2 supersampled). The known-answer tests of
// the calibration use it; nothing here is taken from real data.
#include <cmath>
#include <vector>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/board_detection.h"
#include "core/camera_model.h"

namespace twinlabel::testing {

// The board's texture: `px_per_mm` pixels per mm, covering board x, y in [x0, x0 + width) mm (and y likewise).
struct BoardTexture {
  cv::Mat image;  // 8-bit grey
  double px_per_mm = 1;
  double x0_mm = 0, y0_mm = 0;
};

// A chessboard with `spec.cols` x `spec.rows` inner corners (corner (c, r) at (c, r) * square mm) and one square
// of white margin around it.
inline BoardTexture ChessboardTexture(const BoardSpec& spec, double px_per_mm) {
  BoardTexture t;
  t.px_per_mm = px_per_mm;
  const double sq = spec.square_mm;
  t.x0_mm = -2 * sq;
  t.y0_mm = -2 * sq;
  const int w = static_cast<int>(std::lround((spec.cols + 3) * sq * px_per_mm));
  const int h = static_cast<int>(std::lround((spec.rows + 3) * sq * px_per_mm));
  t.image = cv::Mat(h, w, CV_8U, cv::Scalar(255));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double bx = t.x0_mm + (x + 0.5) / px_per_mm, by = t.y0_mm + (y + 0.5) / px_per_mm;
      if (bx < -sq || by < -sq || bx >= spec.cols * sq || by >= spec.rows * sq) continue;
      const int i = static_cast<int>(std::floor(bx / sq)), j = static_cast<int>(std::floor(by / sq));
      if (((i + j) % 2 + 2) % 2 == 0) t.image.at<uchar>(y, x) = 20;
    }
  }
  return t;
}

// OpenCV's drawing of the ChArUco board (cols x rows squares, board x, y in [0, cols * square] mm) with a margin.
inline BoardTexture CharucoTexture(const BoardSpec& spec, double px_per_mm) {
  BoardTexture t;
  t.px_per_mm = px_per_mm;
  const double margin_mm = spec.square_mm;
  t.x0_mm = -margin_mm;
  t.y0_mm = -margin_mm;
  auto board = cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_mm),
                                               static_cast<float>(spec.marker_mm),
                                               cv::aruco::getPredefinedDictionary(spec.dictionary_id));
  const int margin = static_cast<int>(std::lround(margin_mm * px_per_mm));
  const cv::Size size(static_cast<int>(std::lround(spec.cols * spec.square_mm * px_per_mm)) + 2 * margin,
                      static_cast<int>(std::lround(spec.rows * spec.square_mm * px_per_mm)) + 2 * margin);
  board->draw(size, t.image, margin, 1);
  return t;
}

// Casts rays of a 2x supersampled grid of `camera`'s image once; reused for every pose.
class BoardRenderer {
 public:
  explicit BoardRenderer(const CameraModel& camera) : camera_(camera) {
    const int w = camera.width * kSuper, h = camera.height * kSuper;
    rays_.resize(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector2d pixel((x + 0.5) / kSuper - 0.5, (y + 0.5) / kSuper - 0.5);
        rays_[static_cast<size_t>(y) * w + x] = camera.UnprojectRay(pixel);
      }
  }

  // The image of `texture` on the board plane at cam_from_board = (R, t) (mm), background mid-grey.
  cv::Mat Render(const BoardTexture& texture, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) const {
    const int w = camera_.width * kSuper, h = camera_.height * kSuper;
    cv::Mat map_x(h, w, CV_32F), map_y(h, w, CV_32F);
    const Eigen::Vector3d n = R.col(2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector3d& d = rays_[static_cast<size_t>(y) * w + x];
        float mx = -1e6f, my = -1e6f;
        const double denom = n.dot(d);
        if (std::isfinite(denom) && std::abs(denom) > 1e-9) {
          const double s = n.dot(t) / denom;
          if (s > 0) {
            const Eigen::Vector3d b = R.transpose() * (s * d - t);
            mx = static_cast<float>((b.x() - texture.x0_mm) * texture.px_per_mm - 0.5);
            my = static_cast<float>((b.y() - texture.y0_mm) * texture.px_per_mm - 0.5);
          }
        }
        map_x.at<float>(y, x) = mx;
        map_y.at<float>(y, x) = my;
      }
    cv::Mat big, out;
    cv::remap(texture.image, big, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
    cv::resize(big, out, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_AREA);
    return out;
  }

 private:
  static constexpr int kSuper = 2;
  CameraModel camera_;
  std::vector<Eigen::Vector3d> rays_;
};

// cam_from_board for a board centred at `centre_mm` (board frame) seen at `position_mm` (camera frame), turned by
// rx, ry, rz degrees about the camera's axes.
inline std::pair<Eigen::Matrix3d, Eigen::Vector3d> BoardPose(const Eigen::Vector3d& centre_mm,
                                                             const Eigen::Vector3d& position_mm, double rx_deg,
                                                             double ry_deg, double rz_deg) {
  const double k = M_PI / 180.0;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rx_deg * k, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(ry_deg * k, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rz_deg * k, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  return {R, position_mm - R * centre_mm};
}

// Eight poses that fill a 640x480-ish view at about 450 mm, tilted up to 35 degrees.
inline std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> EightPoses(const Eigen::Vector3d& centre_mm) {
  return {BoardPose(centre_mm, {0, 0, 420}, 0, 0, 0),       BoardPose(centre_mm, {-60, -40, 450}, 30, -20, 5),
          BoardPose(centre_mm, {60, -40, 460}, -25, 30, -8), BoardPose(centre_mm, {-60, 45, 440}, -30, -25, 10),
          BoardPose(centre_mm, {60, 45, 470}, 25, 30, -5),   BoardPose(centre_mm, {0, -50, 500}, 35, 0, 15),
          BoardPose(centre_mm, {0, 50, 430}, -35, 5, -15),   BoardPose(centre_mm, {-20, 0, 380}, 0, 35, 30)};
}

}  // namespace twinlabel::testing
