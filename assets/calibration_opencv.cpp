// OpenCV FileStorage calibration readers: our keys, OpenCV's calibration/stereo_calib samples and ROS camera_info.
#include <filesystem>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>

#include <opencv2/core.hpp>
#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>

#include "assets/calibration_formats.h"
#include "assets/yaml_guard.h"

namespace twinlabel::calibration_internal {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Opens a FileStorage file; YAML without the "%YAML" directive (ROS writes none) is read from memory with one.
Status OpenStorage(const std::string& path, cv::FileStorage* storage) {
  std::string text = ReadText(path);
  if (text.empty()) return Status::Error("the file is empty or cannot be read");
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // a UTF-8 byte-order mark: OpenCV refuses it
  const size_t first = text.find_first_not_of(" \t\r\n\xEF\xBB\xBF");
  if (first == std::string::npos) return Status::Error("the file is empty");
  // OpenCV 4.6's parsers read past the end of the buffer on some binary inputs (found by fuzzing: an XML header
  // followed by a NUL byte crashes cv::FileStorage::open). Calibration files are text: refuse control bytes.
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && c != '\t' && c != '\n' && c != '\r') {
      return Status::Error("not a text file (control byte " + std::to_string(u) + "); not a calibration");
    }
  }
  const bool xml_or_json = text[first] == '<' || text[first] == '{';
  const bool has_directive = text.compare(first, 5, "%YAML") == 0;
  // OpenCV 4.6's YAML parser never returns on some malformed layouts (found by fuzzing): refuse those first.
  if (!xml_or_json) {
    if (Status s = CheckYamlLayoutForOpenCv(text); !s.ok()) return s;
  }
  try {
    if (xml_or_json || has_directive) {
      storage->open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    } else {
      storage->open("%YAML:1.0\n" + text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    }
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("not a readable OpenCV FileStorage/YAML file (") + e.err + ")");
  } catch (const std::exception& e) {  // found by fuzzing: OpenCV's parser also lets std exceptions out
    return Status::Error(std::string("not a readable OpenCV FileStorage/YAML file (") + e.what() + ")");
  }
  if (!storage->isOpened()) return Status::Error("not a readable OpenCV FileStorage/YAML file");
  return Status::Ok();
}

// Most values a calibration matrix may hold (the largest we read are 4x4; distortion has at most 14).
constexpr int64_t kMaxMatrixValues = 1024;

// A matrix node: an !!opencv-matrix, a ROS {rows, cols, data} map, or a plain sequence of numbers (1 x N).
StatusOr<Eigen::MatrixXd> ReadMatrixNode(const cv::FileNode& node, const std::string& key) {
  if (node.empty() || node.isNone()) return Status::Error("missing '" + key + "'");
  try {
    if (node.isSeq() || (node.isMap() && node["dt"].empty() && !node["data"].empty())) {
      const cv::FileNode data = node.isSeq() ? node : node["data"];
      std::vector<double> values;
      for (const cv::FileNode& v : data) {
        if (!v.isReal() && !v.isInt()) return Status::Error("'" + key + "' holds a value that is not a number");
        values.push_back(static_cast<double>(v));
      }
      int rows = 1, cols = static_cast<int>(values.size());
      if (node.isMap()) {
        rows = node["rows"].empty() ? 1 : static_cast<int>(node["rows"]);
        cols = node["cols"].empty() ? static_cast<int>(values.size()) : static_cast<int>(node["cols"]);
      }
      // In 64 bits, and never negative: "rows: 65536, cols: 65536, data: []" must not pass as 0 values.
      if (rows < 0 || cols < 0 || int64_t{rows} * cols != static_cast<int64_t>(values.size()))
        return Status::Error("'" + key + "' says " + std::to_string(rows) + "x" + std::to_string(cols) + " but has " +
                             std::to_string(values.size()) + " values");
      Eigen::MatrixXd m(rows, cols);
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) m(r, c) = values[r * cols + c];
      return m;
    }
    if (node.isMap()) {
      // OpenCV allocates rows x cols from the file before it reads the data, and reads a size that is not a
      // number as INT_MAX: "rows: 1, cols: <damaged>" reserved 17 GB (found by fuzzing, where ASan's shadow of it
      // alone was 2 GB). Calibration matrices are small: bound the sizes first.
      const cv::FileNode rows = node["rows"], cols = node["cols"];
      if (!rows.isInt() || !cols.isInt() || static_cast<int>(rows) < 0 || static_cast<int>(cols) < 0)
        return Status::Error("'" + key + "' has no whole-number rows and cols");
      if (int64_t{static_cast<int>(rows)} * static_cast<int>(cols) > kMaxMatrixValues)
        return Status::Error("'" + key + "' says " + std::to_string(static_cast<int>(rows)) + "x" +
                             std::to_string(static_cast<int>(cols)) + ": a calibration matrix has at most " +
                             std::to_string(kMaxMatrixValues) + " values");
    }
    cv::Mat mat;
    node >> mat;
    if (mat.empty()) return Status::Error("'" + key + "' is not a matrix");
    mat.convertTo(mat, CV_64F);
    Eigen::MatrixXd m;
    cv::cv2eigen(mat, m);
    return m;
  } catch (const cv::Exception& e) {
    return Status::Error("'" + key + "' cannot be read as a matrix (" + e.err + ")");
  } catch (const std::exception& e) {
    return Status::Error("'" + key + "' cannot be read as a matrix (" + e.what() + ")");
  }
}

StatusOr<Eigen::Matrix3d> ReadK(const cv::FileNode& node, const std::string& key) {
  auto m = ReadMatrixNode(node, key);
  if (!m.ok()) return m.status();
  if (m->rows() * m->cols() != 9)
    return Status::Error("'" + key + "' must be 3x3, got " + std::to_string(m->rows()) + "x" + std::to_string(m->cols()));
  Eigen::Matrix3d K;
  for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = (*m)(i / m->cols(), i % m->cols());
  return K;
}

StatusOr<std::vector<double>> ReadDistortion(const cv::FileNode& node, const std::string& key) {
  if (node.empty() || node.isNone()) return std::vector<double>{};
  // An empty matrix (rows or cols 0, as some writers store "no distortion") is no distortion. Not a product of
  // the two: OpenCV reads a non-numeric entry as INT_MAX, and INT_MAX * 5 overflowed int (found by fuzzing).
  if (node.isMap() && !node["rows"].empty() && !node["cols"].empty() &&
      (static_cast<int>(node["rows"]) == 0 || static_cast<int>(node["cols"]) == 0))
    return std::vector<double>{};
  auto m = ReadMatrixNode(node, key);
  if (!m.ok()) return m.status();
  if (m->rows() != 1 && m->cols() != 1) return Status::Error("'" + key + "' must be a vector");
  std::vector<double> d(m->data(), m->data() + m->size());
  return NormaliseDistortion(d, key);
}

// An image size entry; 0 when absent. Values beyond int (a damaged file) come back as INT_MAX so that the size
// check refuses them instead of the conversion wrapping.
int ReadInt(const cv::FileNode& node) {
  if (node.empty() || (!node.isInt() && !node.isReal())) return 0;
  const double v = static_cast<double>(node);
  if (!(v > std::numeric_limits<int>::min() && v < std::numeric_limits<int>::max()))
    return std::numeric_limits<int>::max();
  return static_cast<int>(v);
}

void ReadOptionalQ(const cv::FileNode& node, Calibration* calibration) {
  auto q = ReadMatrixNode(node, "Q");
  if (q.ok() && q->rows() == 4 && q->cols() == 4) calibration->Q = Eigen::Matrix4d(*q);
}

Status ReadStereoExtrinsics(const cv::FileNode& root, Calibration* calibration) {
  auto R = ReadMatrixNode(root["R"], "R");
  if (!R.ok()) return R.status();
  auto T = ReadMatrixNode(root["T"], "T");
  if (!T.ok()) return T.status();
  auto rigid = MakeRigid(*R, *T, "R/T");
  if (!rigid.ok()) return rigid.status();
  calibration->right_from_left = *rigid;
  ReadOptionalQ(root["Q"], calibration);
  return Status::Ok();
}

// Our keys, also written by OpenCV's calibration sample (left_intrinsics.yml).
StatusOr<Calibration> ReadOurs(const cv::FileNode& root, const CalibrationReadOptions& options) {
  const int width = ReadInt(root["image_width"]), height = ReadInt(root["image_height"]);
  auto K = ReadK(root["camera_matrix"], "camera_matrix");
  if (!K.ok()) return K.status();
  auto dist = ReadDistortion(root["distortion_coefficients"], "distortion_coefficients");
  if (!dist.ok()) return dist.status();
  Calibration calibration;
  auto left = MakeCamera(*K, *dist, width, height, options, "camera_matrix");
  if (!left.ok()) return left.status();
  calibration.left = *left;
  if (!root["right_camera_matrix"].empty()) {
    auto K2 = ReadK(root["right_camera_matrix"], "right_camera_matrix");
    if (!K2.ok()) return K2.status();
    auto dist2 = ReadDistortion(root["right_distortion_coefficients"], "right_distortion_coefficients");
    if (!dist2.ok()) return dist2.status();
    const int w2 = root["right_image_width"].empty() ? width : ReadInt(root["right_image_width"]);
    const int h2 = root["right_image_height"].empty() ? height : ReadInt(root["right_image_height"]);
    auto right = MakeCamera(*K2, *dist2, w2, h2, options, "right_camera_matrix");
    if (!right.ok()) return right.status();
    calibration.right = *right;
    if (root["R"].empty() || root["T"].empty())
      return Status::Error("a right camera is given but R and T (right_from_left) are missing");
    if (Status s = ReadStereoExtrinsics(root, &calibration); !s.ok()) return s;
  }
  ReadOptionalQ(root["Q"], &calibration);
  return calibration;
}

StatusOr<Calibration> ReadRos(const cv::FileNode& root, const CalibrationReadOptions& options) {
  const int width = ReadInt(root["image_width"]), height = ReadInt(root["image_height"]);
  auto K = ReadK(root["camera_matrix"], "camera_matrix");
  if (!K.ok()) return K.status();
  std::string model;
  if (!root["distortion_model"].empty()) model = static_cast<std::string>(root["distortion_model"]);
  auto dist = ReadDistortion(root["distortion_coefficients"], "distortion_coefficients");
  if (!dist.ok()) return dist.status();
  if (model == "equidistant" || model == "fisheye")
    return Status::Error("the ROS '" + model + "' (fisheye) model is not supported; recalibrate with plumb_bob or "
                         "rational_polynomial");
  if (model == "plumb_bob" && !dist->empty() && dist->size() != 4 && dist->size() != 5)
    return Status::Error("plumb_bob needs 5 distortion coefficients, got " + std::to_string(dist->size()));
  if (model == "rational_polynomial" && !dist->empty() && dist->size() != 8)
    return Status::Error("rational_polynomial needs 8 distortion coefficients, got " + std::to_string(dist->size()));
  if (!model.empty() && model != "plumb_bob" && model != "rational_polynomial")
    return Status::Error("unknown ROS distortion_model '" + model + "' (supported: plumb_bob, rational_polynomial)");
  Calibration calibration;
  auto cam = MakeCamera(*K, *dist, width, height, options, "camera_matrix");
  if (!cam.ok()) return cam.status();
  calibration.left = *cam;
  return calibration;
}

fs::path FindSibling(const fs::path& file, const std::string& stem) {
  for (const char* ext : {".yml", ".yaml", ".xml", ".json"}) {
    const fs::path candidate = file.parent_path() / (stem + ext);
    if (fs::exists(candidate)) return candidate;
  }
  return {};
}

StatusOr<Calibration> ReadStereoCalib(const cv::FileNode& root, const std::string& path,
                                      const CalibrationReadOptions& options) {
  const int width = ReadInt(root["image_width"]), height = ReadInt(root["image_height"]);
  auto M1 = ReadK(root["M1"], "M1");
  if (!M1.ok()) return M1.status();
  auto D1 = ReadDistortion(root["D1"], "D1");
  if (!D1.ok()) return D1.status();
  Calibration calibration;
  auto left = MakeCamera(*M1, *D1, width, height, options, "M1");
  if (!left.ok()) return left.status();
  calibration.left = *left;
  if (root["M2"].empty()) return calibration;
  auto M2 = ReadK(root["M2"], "M2");
  if (!M2.ok()) return M2.status();
  auto D2 = ReadDistortion(root["D2"], "D2");
  if (!D2.ok()) return D2.status();
  auto right = MakeCamera(*M2, *D2, width, height, options, "M2");
  if (!right.ok()) return right.status();
  calibration.right = *right;
  if (!root["R"].empty() && !root["T"].empty()) {
    if (Status s = ReadStereoExtrinsics(root, &calibration); !s.ok()) return s;
    return calibration;
  }
  // stereo_calib writes intrinsics.yml and extrinsics.yml side by side.
  const fs::path extrinsics = FindSibling(path, "extrinsics");
  if (extrinsics.empty()) return calibration;  // intrinsics only: two cameras without extrinsics
  cv::FileStorage storage;
  if (Status s = OpenStorage(extrinsics.string(), &storage); !s.ok()) return s.WithContext(extrinsics.string());
  if (Status s = ReadStereoExtrinsics(storage.root(), &calibration); !s.ok()) return s.WithContext(extrinsics.string());
  return calibration;
}

std::string ListKeys(const cv::FileNode& root) {
  std::string keys;
  for (const cv::FileNode& n : root) {
    if (!keys.empty()) keys += ", ";
    keys += n.name();
  }
  return keys.empty() ? "none" : keys;
}

}  // namespace

StatusOr<Calibration> ReadFileStorageCalibration(const std::string& path, const CalibrationReadOptions& options) {
  cv::FileStorage storage;
  if (Status s = OpenStorage(path, &storage); !s.ok()) return s;
  const cv::FileNode root = storage.root();
  if (!root.isMap()) return Status::Error("the file holds no key: value pairs");
  try {
    if (!root["camera_matrix"].empty()) {
      const bool ros = !root["distortion_model"].empty() ||
                       (root["camera_matrix"].isMap() && root["camera_matrix"]["dt"].empty());
      return ros ? ReadRos(root, options) : ReadOurs(root, options);
    }
    if (!root["M1"].empty()) return ReadStereoCalib(root, path, options);
    if (!root["R"].empty() && !root["T"].empty()) {
      const fs::path intrinsics = FindSibling(path, "intrinsics");
      if (intrinsics.empty())
        return Status::Error("this holds stereo extrinsics (R, T) only; put intrinsics.yml (M1 D1 M2 D2) next to it "
                             "or pass a file with camera_matrix");
      auto calibration = ReadFileStorageCalibration(intrinsics.string(), options);
      if (!calibration.ok()) return calibration.status().WithContext(intrinsics.string());
      return calibration;
    }
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("OpenCV could not read a value (") + e.err + ")");
  } catch (const std::exception& e) {
    return Status::Error(std::string("OpenCV could not read a value (") + e.what() + ")");
  }
  return Status::Error("no calibration keys found (expected camera_matrix + distortion_coefficients, or M1 D1 "
                       "[M2 D2 R T]); the file has: " + ListKeys(root));
}

CalibrationFormat ClassifyFileStorage(const std::string& path) {
  cv::FileStorage storage;
  if (!OpenStorage(path, &storage).ok()) return CalibrationFormat::kUnknown;
  const cv::FileNode root = storage.root();
  if (!root.isMap()) return CalibrationFormat::kUnknown;
  if (!root["camera_matrix"].empty()) {
    const bool ros = !root["distortion_model"].empty() ||
                     (root["camera_matrix"].isMap() && root["camera_matrix"]["dt"].empty());
    return ros ? CalibrationFormat::kRosCameraInfo : CalibrationFormat::kOpenCvFileStorage;
  }
  if (!root["M1"].empty() || (!root["R"].empty() && !root["T"].empty())) return CalibrationFormat::kOpenCvStereoCalib;
  return CalibrationFormat::kUnknown;
}

bool LooksLikeFileStorage(const std::string& head) {
  const size_t first = head.find_first_not_of(" \t\r\n\xEF\xBB\xBF");
  if (first == std::string::npos) return false;
  const char c = head[first];
  if (c == '<' || c == '{' || c == '%') return true;
  // YAML without directive: a "key:" line.
  std::istringstream lines(head);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0) continue;
    bool key = true;
    for (size_t i = 0; i < colon; ++i) {
      const char k = line[i];
      if (!(std::isalnum(static_cast<unsigned char>(k)) || k == '_' || k == ' ')) key = false;
    }
    if (key && std::isalpha(static_cast<unsigned char>(line[line.find_first_not_of(' ')]))) return true;
  }
  return false;
}

StatusOr<Eigen::MatrixXd> ReadFirstFileStorageMatrix(const std::string& path) {
  cv::FileStorage storage;
  if (Status s = OpenStorage(path, &storage); !s.ok()) return s;
  try {
    const cv::FileNode root = storage.root();
    for (const cv::FileNode& node : root) {
      auto m = ReadMatrixNode(node, node.name());
      if (m.ok()) return m;
    }
  } catch (const std::exception& e) {  // a malformed file can make even node names throw (cv::Exception too)
    return Status::Error(std::string("unreadable OpenCV file storage (") + e.what() + ")");
  }
  return Status::Error("no matrix found in the file");
}

}  // namespace twinlabel::calibration_internal
