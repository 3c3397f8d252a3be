// scikit-surgery calibration sets: calib.left.intrinsic(s).txt|xml, calib.left.distortion.*, calib.right.*,
// calib.l2r.4x4|txt (right_from_left), calib.r2l.txt (left_from_right), calib.{l2r,r2l}.{rotation,translation}.*,
// and the mono calib.intrinsics.txt + calib.distortion.txt.
#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "assets/calibration_formats.h"

namespace twinlabel::calibration_internal {
namespace {

namespace fs = std::filesystem;

// The role of one file in the set, e.g. "left.intrinsic", "right.distortion", "l2r", "r2l.rotation".
std::string Role(const std::string& filename) {
  std::string name = filename;
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::vector<std::string> tokens;
  std::stringstream ss(name);
  for (std::string t; std::getline(ss, t, '.');) tokens.push_back(t);
  if (tokens.size() < 3 || tokens[0] != "calib") return "";
  const std::string& ext = tokens.back();
  if (ext != "txt" && ext != "4x4" && ext != "xml" && ext != "yml" && ext != "yaml") return "";
  std::vector<std::string> body(tokens.begin() + 1, tokens.end() - 1);
  if (ext == "4x4") body.push_back("4x4");
  if (body.empty()) return "";
  auto kind = [](const std::string& t) -> std::string {
    if (t.rfind("intrinsic", 0) == 0) return "intrinsic";
    if (t.rfind("distortion", 0) == 0) return "distortion";
    return "";
  };
  if (body.size() == 1 && !kind(body[0]).empty()) return "left." + kind(body[0]);  // mono set
  if (body.size() == 2 && (body[0] == "left" || body[0] == "right") && !kind(body[1]).empty())
    return body[0] + "." + kind(body[1]);
  if (body[0] == "l2r" || body[0] == "r2l") {
    if (body.size() == 1 || (body.size() == 2 && body[1] == "4x4")) return body[0];
    if (body.size() == 2 && (body[1] == "rotation" || body[1] == "translation")) return body[0] + "." + body[1];
  }
  return "";
}

std::map<std::string, fs::path> ListSet(const fs::path& dir) {
  std::map<std::string, fs::path> set;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string role = Role(entry.path().filename().string());
    if (role.empty()) continue;
    // Prefer .txt/.4x4 over .xml when both exist; otherwise keep the first by name for determinism.
    auto it = set.find(role);
    if (it == set.end() || entry.path().filename().string() < it->second.filename().string()) set[role] = entry.path();
  }
  return set;
}

StatusOr<Eigen::MatrixXd> ReadPart(const fs::path& file) {
  auto m = ReadMatrixFile(file.string());
  if (!m.ok()) return m.status().WithContext(file.filename().string());
  return m;
}

StatusOr<CameraModel> ReadCamera(const std::map<std::string, fs::path>& set, const std::string& side,
                                 const CalibrationReadOptions& options) {
  const fs::path intrinsic = set.at(side + ".intrinsic");
  auto K = ReadPart(intrinsic);
  if (!K.ok()) return K.status();
  if (K->rows() != 3 || K->cols() != 3)
    return Status::Error(intrinsic.filename().string() + ": the intrinsic matrix must be 3x3");
  std::vector<double> dist;
  if (auto it = set.find(side + ".distortion"); it != set.end()) {
    auto D = ReadPart(it->second);
    if (!D.ok()) return D.status();
    if (D->rows() != 1 && D->cols() != 1)
      return Status::Error(it->second.filename().string() + ": distortion must be one row of coefficients");
    dist.assign(D->data(), D->data() + D->size());
  }
  return MakeCamera(Eigen::Matrix3d(*K), dist, 0, 0, options, intrinsic.filename().string());
}

StatusOr<Rigid3> ReadTransform4(const fs::path& file) {
  auto m = ReadPart(file);
  if (!m.ok()) return m.status();
  if (!((m->rows() == 4 || m->rows() == 3) && m->cols() == 4))
    return Status::Error(file.filename().string() + ": expected a 4x4 (or 3x4) transform");
  return MakeRigid(m->topLeftCorner(3, 3), m->topRightCorner(3, 1), file.filename().string());
}

StatusOr<Rigid3> ReadRotationTranslation(const fs::path& rotation, const fs::path& translation) {
  auto R = ReadPart(rotation);
  if (!R.ok()) return R.status();
  auto T = ReadPart(translation);
  if (!T.ok()) return T.status();
  return MakeRigid(*R, *T, rotation.filename().string());
}

// right_from_left from whichever of l2r / r2l the set has (l2r preferred; r2l is its inverse).
StatusOr<std::optional<Rigid3>> ReadExtrinsics(const std::map<std::string, fs::path>& set) {
  auto has = [&](const std::string& role) { return set.count(role) > 0; };
  if (has("l2r")) {
    auto t = ReadTransform4(set.at("l2r"));
    if (!t.ok()) return t.status();
    return std::optional<Rigid3>(*t);
  }
  if (has("l2r.rotation") && has("l2r.translation")) {
    auto t = ReadRotationTranslation(set.at("l2r.rotation"), set.at("l2r.translation"));
    if (!t.ok()) return t.status();
    return std::optional<Rigid3>(*t);
  }
  if (has("r2l")) {
    auto t = ReadTransform4(set.at("r2l"));
    if (!t.ok()) return t.status();
    return std::optional<Rigid3>(t->Inverse());
  }
  if (has("r2l.rotation") && has("r2l.translation")) {
    auto t = ReadRotationTranslation(set.at("r2l.rotation"), set.at("r2l.translation"));
    if (!t.ok()) return t.status();
    return std::optional<Rigid3>(t->Inverse());
  }
  if (has("l2r.rotation") || has("l2r.translation") || has("r2l.rotation") || has("r2l.translation"))
    return Status::Error("the stereo extrinsics need both calib.*.rotation and calib.*.translation files");
  return std::optional<Rigid3>();
}

}  // namespace

bool IsScikitSurgeryFileName(const std::string& filename) { return !Role(filename).empty(); }

bool HasScikitSurgeryFiles(const std::string& directory) {
  const auto set = ListSet(directory);
  return set.count("left.intrinsic") > 0;
}

StatusOr<Calibration> ReadScikitSurgeryCalibration(const std::string& directory,
                                                   const CalibrationReadOptions& options) {
  const auto set = ListSet(directory);
  if (!set.count("left.intrinsic"))
    return Status::Error("scikit-surgery set without calib.left.intrinsic.txt (or calib.intrinsics.txt) in " +
                         directory);
  Calibration calibration;
  auto left = ReadCamera(set, "left", options);
  if (!left.ok()) return left.status();
  calibration.left = *left;
  if (set.count("right.intrinsic")) {
    auto right = ReadCamera(set, "right", options);
    if (!right.ok()) return right.status();
    calibration.right = *right;
    auto extrinsics = ReadExtrinsics(set);
    if (!extrinsics.ok()) return extrinsics.status();
    calibration.right_from_left = *extrinsics;
  }
  return calibration;
}

}  // namespace twinlabel::calibration_internal
