#include "app/describe.h"

#include <cmath>

#include "assets/calibration_formats.h"
#include "assets/calibration_io.h"

namespace twinlabel::app {
namespace {

nlohmann::json DescribeCamera(const CameraModel& cam) {
  nlohmann::json j;
  if (cam.width > 0 && cam.height > 0) {
    j["width"] = cam.width;
    j["height"] = cam.height;
  } else {
    j["width"] = nullptr;
    j["height"] = nullptr;
  }
  j["K"] = {{cam.fx, 0.0, cam.cx}, {0.0, cam.fy, cam.cy}, {0.0, 0.0, 1.0}};
  j["distortion"] = cam.Distortion();
  // Horizontal field of view, when the size is known (degrees, for people).
  if (cam.width > 0) j["hfov_deg"] = 2.0 * std::atan(cam.width / (2.0 * cam.fx)) * 180.0 / M_PI;
  return j;
}

}  // namespace

StatusOr<nlohmann::json> DescribeCalibration(const std::string& path) {
  auto format = DetectCalibrationFormat(path);
  if (!format.ok()) return format.status();
  CalibrationReadOptions options;
  options.allow_unknown_size = true;  // describe what is there; the size is asked for when the file is used
  auto calibration = ReadCalibration(path, options);
  if (!calibration.ok()) return calibration.status();
  nlohmann::json doc;
  doc["kind"] = "calibration";
  doc["format"] = CalibrationFormatName(*format);
  doc["stereo"] = calibration->IsStereo();
  doc["left"] = DescribeCamera(calibration->left);
  if (calibration->left.width <= 0) doc["size_note"] = "the file stores no image size; it comes from the video";
  if (calibration->right) doc["right"] = DescribeCamera(*calibration->right);
  if (calibration->right_from_left) {
    const Rigid3& t = *calibration->right_from_left;
    const auto r = t.RotationRowMajor();
    doc["right_from_left"] = {{"R", std::vector<double>(r.begin(), r.end())},
                              {"t", {t.translation.x(), t.translation.y(), t.translation.z()}}};
    doc["baseline_mm"] = t.translation.norm();
    doc["stereo_angle_deg"] = RotationDistance(Rigid3::Identity(), t) * 180.0 / M_PI;
  }
  if (calibration->Q) {
    nlohmann::json q = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) q.push_back({(*calibration->Q)(i, 0), (*calibration->Q)(i, 1), (*calibration->Q)(i, 2),
                                             (*calibration->Q)(i, 3)});
    doc["Q"] = q;
  }
  doc["units"] = "mm";
  return doc;
}

}  // namespace twinlabel::app
