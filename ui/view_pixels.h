#pragma once
// Conversions between the viewport's screen positions and image pixels (pixel centres at integer coordinates, the
// first pixel's centre at (0, 0)). The viewport shows either the undistorted frame (its pixels are the pinhole
// image of K) or the raw, distorted one; stored geometry (observed contours, regions) is in raw pixels.
#include <imgui.h>

#include <Eigen/Core>

#include "core/camera_model.h"
#include "session/roi_drawing.h"
#include "ui/app_state.h"

namespace twinlabel::ui {

// Screen position of a pixel of the shown image, and back.
inline ImVec2 ScreenFromPixel(const ViewState& v, const ImVec2& origin, double u, double w) {
  return ImVec2(origin.x + v.pan_x + static_cast<float>((u + 0.5) * v.zoom),
                origin.y + v.pan_y + static_cast<float>((w + 0.5) * v.zoom));
}
inline Eigen::Vector2d PixelFromScreen(const ViewState& v, const ImVec2& origin, const ImVec2& p) {
  return {(p.x - origin.x - v.pan_x) / v.zoom - 0.5, (p.y - origin.y - v.pan_y) / v.zoom - 0.5};
}

// The pinhole pixel of a pixel of the shown image (the undistorted image is already pinhole).
inline Eigen::Vector2d PinholeFromShown(const ViewState& v, const CameraModel& cam, const Eigen::Vector2d& px) {
  if (v.undistort || !cam.HasDistortion()) return px;
  return cam.UndistortPixel(px);
}
// The raw pixel of a pixel of the shown image, and back.
inline Eigen::Vector2d RawFromShown(const ViewState& v, const CameraModel& cam, const Eigen::Vector2d& px) {
  if (!v.undistort || !cam.HasDistortion()) return px;
  return RawFromPinholePixel(cam, px);
}
inline Eigen::Vector2d ShownFromRaw(const ViewState& v, const CameraModel& cam, const Eigen::Vector2d& raw) {
  if (!v.undistort || !cam.HasDistortion()) return raw;
  return cam.UndistortPixel(raw);
}
// Screen position of a raw pixel.
inline ImVec2 ScreenFromRawPixel(const ViewState& v, const CameraModel& cam, const ImVec2& origin,
                                 const Eigen::Vector2d& raw) {
  const Eigen::Vector2d px = ShownFromRaw(v, cam, raw);
  return ScreenFromPixel(v, origin, px.x(), px.y());
}

}  // namespace twinlabel::ui
