#include "assets/calibration_size.h"

#include <cmath>
#include <cstdio>

namespace twinlabel {
namespace {

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

}  // namespace

CalibrationSizeCheck CompareCalibrationSize(const CameraModel& camera, int video_width, int video_height) {
  CalibrationSizeCheck check;
  if (camera.width <= 0 || camera.height <= 0 || video_width <= 0 || video_height <= 0) {
    check.message = "cannot compare sizes: calibration " + Size(camera.width, camera.height) + ", video " +
                    Size(video_width, video_height);
    return check;
  }
  check.scale_x = static_cast<double>(video_width) / camera.width;
  check.scale_y = static_cast<double>(video_height) / camera.height;
  if (video_width == camera.width && video_height == camera.height) {
    check.same_size = true;
    return check;
  }
  const std::string sizes =
      "the calibration is for " + Size(camera.width, camera.height) + " but the video is " + Size(video_width, video_height);
  // A pure resize: one factor explains both sizes to within half a pixel (rounding of odd sizes).
  const double s = check.scale_x;
  if (std::abs(camera.height * s - video_height) <= 0.5 + 1e-9 || std::abs(check.scale_x - check.scale_y) < 1e-9) {
    check.pure_resize = true;
    check.message = sizes + ": a pure resize by " + Number(s) + "; the calibration can be scaled by that factor";
    return check;
  }
  auto near_integer_ratio = [](double r) {
    const double v = r >= 1 ? r : 1.0 / r;
    return std::abs(v - std::round(v)) < 1e-6;
  };
  if (near_integer_ratio(check.scale_x) && near_integer_ratio(check.scale_y)) {
    check.anisotropic_resize = true;
    check.message = sizes + ": scaled by " + Number(check.scale_x) + " horizontally and " + Number(check.scale_y) +
                    " vertically (an interlaced field or a squeezed stereo layout?)";
    return check;
  }
  check.message = sizes + ": this calibration is for another resolution or crop (scale " + Number(check.scale_x) +
                  " x " + Number(check.scale_y) + "); use the calibration made for this video";
  return check;
}

Status CheckCalibrationSize(const CameraModel& camera, int video_width, int video_height) {
  const CalibrationSizeCheck check = CompareCalibrationSize(camera, video_width, video_height);
  return check.same_size ? Status::Ok() : Status::Error(check.message);
}

StatusOr<CameraModel> CameraForVideo(const CameraModel& camera, int video_width, int video_height, bool allow_resize) {
  const CalibrationSizeCheck check = CompareCalibrationSize(camera, video_width, video_height);
  if (check.same_size) return camera;
  if (check.pure_resize && allow_resize) {
    CameraModel scaled = camera.Scaled(check.scale_x, check.scale_x);
    scaled.width = video_width;
    scaled.height = video_height;
    return scaled;
  }
  return Status::Error(check.message);
}

}  // namespace twinlabel
