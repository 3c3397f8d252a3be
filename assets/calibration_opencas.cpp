// Open-CAS stereo calibration text files (*_Calibration.txt of the Maier-Hein et al. 2014 validation data): a model
// tag "RAT" (OpenCV's rational model), the camera count 2, then per camera width, height, the 3x3 K, the 8
// distortion coefficients k1 k2 p1 p2 k3 k4 k5 k6, R (3x3) and T (3) of camera_from_left (mm); rectification
// homographies may follow and are not needed here.
#include <cmath>
#include <fstream>
#include <sstream>

#include "assets/calibration_formats.h"

namespace twinlabel::calibration_internal {

bool LooksLikeOpenCasCalibration(const std::string& head) {
  std::istringstream in(head);
  std::string tag;
  int cameras = 0;
  return (in >> tag) && tag == "RAT" && (in >> cameras) && cameras >= 1 && cameras <= 2;
}

StatusOr<Calibration> ReadOpenCasCalibration(const std::string& path, const CalibrationReadOptions& options) {
  std::ifstream file(path);
  if (!file) return Status::Error("cannot open " + path);
  std::string tag;
  int cameras = 0;
  if (!(file >> tag) || tag != "RAT" || !(file >> cameras) || cameras < 1 || cameras > 2)
    return Status::Error(path + ": not an Open-CAS calibration (expected \"RAT\" and a camera count of 1 or 2)");
  constexpr int kValuesPerCamera = 2 + 9 + 8 + 9 + 3;
  Calibration calibration;
  for (int c = 0; c < cameras; ++c) {
    double v[kValuesPerCamera];
    for (double& x : v)
      if (!(file >> x) || !std::isfinite(x))
        return Status::Error(path + ": camera " + std::to_string(c + 1) + " has fewer than " +
                             std::to_string(kValuesPerCamera) + " numbers (size, K, 8 distortion, R, T)");
    const double width = v[0], height = v[1];
    if (width < 1 || height < 1 || width > kMaxCalibrationImageSide || height > kMaxCalibrationImageSide ||
        width != std::floor(width) || height != std::floor(height))
      return Status::Error(path + ": camera " + std::to_string(c + 1) + " has an invalid image size");
    Eigen::Matrix3d K;
    K << v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10];
    const std::vector<double> dist(v + 11, v + 19);
    Eigen::MatrixXd R(3, 3), T(3, 1);
    R << v[19], v[20], v[21], v[22], v[23], v[24], v[25], v[26], v[27];
    T << v[28], v[29], v[30];
    CalibrationReadOptions sized = options;
    sized.width_hint = static_cast<int>(width);
    sized.height_hint = static_cast<int>(height);
    const std::string what = c == 0 ? "left camera" : "right camera";
    auto camera = MakeCamera(K, dist, static_cast<int>(width), static_cast<int>(height), sized, what);
    if (!camera.ok()) return camera.status().WithContext(path);
    auto pose = MakeRigid(R, T, what + " extrinsics");
    if (!pose.ok()) return pose.status().WithContext(path);
    if (c == 0) {
      if (pose->translation.norm() > 1e-9 || RotationDistance(*pose, Rigid3::Identity()) > 1e-6)
        return Status::Error(path + ": the first camera's R, T must be the identity (it defines the left frame)");
      calibration.left = *camera;
    } else {
      calibration.right = *camera;
      calibration.right_from_left = *pose;
    }
  }
  return calibration;
}

}  // namespace twinlabel::calibration_internal
