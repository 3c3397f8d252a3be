#include "assets/calibration_formats.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using namespace calibration_internal;

std::string ReadHead(const std::string& path, size_t bytes = 4096) {
  std::ifstream in(path, std::ios::binary);
  std::string head(bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(bytes));
  head.resize(static_cast<size_t>(in.gcount()));
  return head;
}

StatusOr<Eigen::MatrixXd> ReadTextMatrix(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open the file");
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::replace(line.begin(), line.end(), ',', ' ');
    std::replace(line.begin(), line.end(), ';', ' ');
    std::istringstream ss(line);
    std::vector<double> row;
    std::string token;
    while (ss >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0')
        return Status::Error("line " + std::to_string(line_number) + ": '" + token + "' is not a number");
      row.push_back(v);
    }
    if (!row.empty()) rows.push_back(std::move(row));
  }
  if (rows.empty()) return Status::Error("the file holds no numbers");
  const size_t cols = rows[0].size();
  for (const auto& r : rows)
    if (r.size() != cols)
      return Status::Error("rows have different lengths (" + std::to_string(cols) + " and " +
                           std::to_string(r.size()) + " values)");
  Eigen::MatrixXd m(rows.size(), cols);
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < cols; ++c) m(r, c) = rows[r][c];
  if (!m.allFinite()) return Status::Error("the matrix has non-finite values");
  return m;
}

bool IsRigid4(const Eigen::MatrixXd& m) {
  if (m.rows() != 4 || m.cols() != 4) return false;
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  return m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9) &&
         (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-2;
}

bool IsQ(const Eigen::MatrixXd& m) {
  if (m.rows() != 4 || m.cols() != 4) return false;
  return std::abs(m(0, 0) - 1) < 1e-9 && std::abs(m(1, 1) - 1) < 1e-9 && std::abs(m(2, 0)) < 1e-12 &&
         std::abs(m(2, 1)) < 1e-12 && std::abs(m(2, 2)) < 1e-12 && m(2, 3) > 0 && std::abs(m(3, 0)) < 1e-12 &&
         std::abs(m(3, 1)) < 1e-12 && m(3, 2) != 0;
}

// Our, OpenCV or ROS file inside a directory.
fs::path FindFileStorageIn(const fs::path& dir) {
  for (const char* name : {"calib.yaml", "calib.yml", "calibration.yaml", "calibration.yml", "calib.xml",
                           "calibration.xml", "camera_info.yaml", "intrinsics.yml", "intrinsics.yaml",
                           "intrinsics.xml"}) {
    if (fs::exists(dir / name)) return dir / name;
  }
  return {};
}

}  // namespace

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kOpenCvFileStorage: return "opencv";
    case CalibrationFormat::kOpenCvStereoCalib: return "opencv-stereo-calib";
    case CalibrationFormat::kRosCameraInfo: return "ros-camera-info";
    case CalibrationFormat::kScikitSurgery: return "scikit-surgery";
    case CalibrationFormat::kReprojectionQ: return "q-matrix";
    case CalibrationFormat::kOpenCas: return "opencas";
    case CalibrationFormat::kUnknown: return "unknown";
  }
  return "unknown";
}

namespace calibration_internal {

StatusOr<std::vector<double>> NormaliseDistortion(const std::vector<double>& dist, const std::string& what) {
  std::vector<double> d = dist;
  if (d.size() == 12 || d.size() == 14) {
    for (size_t i = 8; i < d.size(); ++i)
      if (d[i] != 0.0)
        return Status::Error(what + ": the thin-prism/tilted distortion terms (s1..s4, tx, ty) are not supported");
    d.resize(8);
  }
  if (d.size() != 0 && d.size() != 4 && d.size() != 5 && d.size() != 8)
    return Status::Error(what + ": distortion must have 0, 4, 5, 8, 12 or 14 coefficients, got " +
                         std::to_string(d.size()));
  for (double v : d)
    if (!std::isfinite(v)) return Status::Error(what + ": a distortion coefficient is not finite");
  return d;
}

StatusOr<CameraModel> MakeCamera(const Eigen::Matrix3d& K, const std::vector<double>& dist, int width, int height,
                                 const CalibrationReadOptions& options, const std::string& what) {
  if (width <= 0 || height <= 0) {
    width = options.width_hint;
    height = options.height_hint;
  }
  const bool unknown = width <= 0 || height <= 0;
  // Sizes feed image allocations (undistortion maps, renders): a damaged file must not ask for gigabytes.
  if (width > kMaxCalibrationImageSide || height > kMaxCalibrationImageSide)
    return Status::Error(what + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
                         " is larger than " + std::to_string(kMaxCalibrationImageSide) +
                         " pixels a side; the file is damaged or not a calibration");
  if (unknown && !options.allow_unknown_size)
    return Status::Error(what + ": the calibration stores no image size; give the size of the video it belongs to");
  auto d = NormaliseDistortion(dist, what);
  if (!d.ok()) return d.status();
  auto cam = CameraModel::FromK(K, unknown ? 1 : width, unknown ? 1 : height, *d);
  if (!cam.ok()) return cam.status().WithContext(what);
  if (unknown) cam->width = cam->height = 0;
  return cam;
}

StatusOr<Rigid3> MakeRigid(const Eigen::MatrixXd& R, const Eigen::MatrixXd& T, const std::string& what) {
  if (T.size() != 3) return Status::Error(what + ": the translation must have 3 values, got " + std::to_string(T.size()));
  const Eigen::Vector3d t(T(0), T(1), T(2));
  Eigen::Matrix3d rotation;
  if (R.size() == 3) {  // a rotation vector (Rodrigues), as OpenCV may store
    const Eigen::Vector3d w(R(0), R(1), R(2));
    const double angle = w.norm();
    rotation = angle < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  } else if (R.rows() == 3 && R.cols() == 3) {
    rotation = R;
  } else {
    return Status::Error(what + ": the rotation must be 3x3 or a 3-vector");
  }
  if (!rotation.allFinite() || !t.allFinite()) return Status::Error(what + ": non-finite values");
  const double err = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-2 || rotation.determinant() < 0)
    return Status::Error(what + ": the rotation is not a rotation matrix (|R^T R - I| = " + std::to_string(err) +
                         ", det = " + std::to_string(rotation.determinant()) + ")");
  return Rigid3(rotation, t);
}

StatusOr<Calibration> CalibrationFromQWithOptions(const Eigen::Matrix4d& Q, const CalibrationReadOptions& options) {
  if (!IsQ(Q))
    return Status::Error("not a reprojection matrix Q = [1 0 0 -cx; 0 1 0 -cy; 0 0 0 f; 0 0 -1/Tx (cx-cx')/Tx]");
  const double cx = -Q(0, 3), cy = -Q(1, 3), f = Q(2, 3);
  const double tx = -1.0 / Q(3, 2);
  const double cx_right = cx - Q(3, 3) * tx;
  Eigen::Matrix3d K_left, K_right;
  K_left << f, 0, cx, 0, f, cy, 0, 0, 1;
  K_right << f, 0, cx_right, 0, f, cy, 0, 0, 1;
  Calibration calibration;
  auto left = MakeCamera(K_left, {}, 0, 0, options, "Q");
  if (!left.ok()) return left.status();
  auto right = MakeCamera(K_right, {}, 0, 0, options, "Q");
  if (!right.ok()) return right.status();
  calibration.left = *left;
  calibration.right = *right;
  calibration.right_from_left = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(tx, 0, 0));
  calibration.Q = Q;
  return calibration;
}

}  // namespace calibration_internal

StatusOr<Calibration> CalibrationFromQ(const Eigen::Matrix4d& Q, int width, int height) {
  CalibrationReadOptions options;
  options.width_hint = width;
  options.height_hint = height;
  return CalibrationFromQWithOptions(Q, options);
}

StatusOr<Eigen::MatrixXd> ReadMatrixFile(const std::string& path) {
  if (!fs::is_regular_file(path)) return Status::Error("no such file: " + path);
  if (LooksLikeFileStorage(ReadHead(path))) return ReadFirstFileStorageMatrix(path);
  return ReadTextMatrix(path);
}

StatusOr<CalibrationFormat> DetectCalibrationFormat(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (HasScikitSurgeryFiles(path)) return CalibrationFormat::kScikitSurgery;
    const fs::path file = FindFileStorageIn(path);
    if (!file.empty()) return DetectCalibrationFormat(file.string());
    return Status::Error("no calibration found in this folder (looked for calib.yaml, calibration.yaml, "
                         "intrinsics.yml, camera_info.yaml and scikit-surgery calib.left.intrinsic.txt)");
  }
  if (!fs::is_regular_file(path, ec)) return Status::Error("no such file: " + path);
  if (IsScikitSurgeryFileName(fs::path(path).filename().string())) return CalibrationFormat::kScikitSurgery;
  const std::string head = ReadHead(path);
  if (LooksLikeOpenCasCalibration(head)) return CalibrationFormat::kOpenCas;
  if (LooksLikeFileStorage(head)) {
    const CalibrationFormat f = ClassifyFileStorage(path);
    if (f == CalibrationFormat::kUnknown) {
      auto probe = ReadFileStorageCalibration(path, {});  // for its message listing the keys
      return Status::Error(probe.ok() ? "unrecognised calibration file" : probe.status().message());
    }
    return f;
  }
  auto m = ReadTextMatrix(path);
  if (!m.ok()) return Status::Error("neither an OpenCV/ROS YAML or XML file nor a numeric matrix (" +
                                    m.status().message() + ")");
  if (IsQ(*m)) return CalibrationFormat::kReprojectionQ;
  if (IsRigid4(*m))
    return Status::Error("this is a 4x4 rigid transform, not a calibration; pass the folder of the calibration set "
                         "(calib.left.intrinsic.txt, calib.left.distortion.txt, calib.l2r.4x4 ...)");
  if (m->rows() == 3 && m->cols() == 3)
    return Status::Error("this is a bare 3x3 matrix; name the files calib.left.intrinsic.txt and "
                         "calib.left.distortion.txt (scikit-surgery) or write an OpenCV YAML with camera_matrix");
  return Status::Error("a " + std::to_string(m->rows()) + "x" + std::to_string(m->cols()) +
                       " numeric matrix is not a calibration format this reader knows");
}

StatusOr<Calibration> ReadCalibration(const std::string& path, const CalibrationReadOptions& options) {
  if (!options.Check()) return Status::Error("image size hints must not be negative");
  auto format = DetectCalibrationFormat(path);
  if (!format.ok()) return format.status();
  const bool is_dir = fs::is_directory(path);
  StatusOr<Calibration> calibration = Status::Error("unsupported calibration format");
  switch (*format) {
    case CalibrationFormat::kScikitSurgery:
      calibration = ReadScikitSurgeryCalibration(is_dir ? path : fs::path(path).parent_path().string(), options);
      break;
    case CalibrationFormat::kOpenCvFileStorage:
    case CalibrationFormat::kOpenCvStereoCalib:
    case CalibrationFormat::kRosCameraInfo:
      calibration = ReadFileStorageCalibration(is_dir ? FindFileStorageIn(path).string() : path, options);
      break;
    case CalibrationFormat::kReprojectionQ: {
      auto m = ReadTextMatrix(path);
      if (!m.ok()) return m.status();
      calibration = CalibrationFromQWithOptions(Eigen::Matrix4d(*m), options);
      break;
    }
    case CalibrationFormat::kOpenCas:
      calibration = ReadOpenCasCalibration(path, options);
      break;
    case CalibrationFormat::kUnknown: break;
  }
  if (!calibration.ok()) return calibration.status();
  if (calibration->right.has_value() != calibration->right_from_left.has_value() && calibration->right_from_left)
    return Status::Error("stereo extrinsics are given without a right camera");
  return calibration;
}

}  // namespace twinlabel
