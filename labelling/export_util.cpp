#include "labelling/export_util.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "core/number_format.h"

namespace twinlabel::export_util {

namespace fs = std::filesystem;

Status WriteImageAtomic(const std::string& path, const cv::Mat& image, const std::vector<int>& params) {
  std::vector<uchar> bytes;
  const std::string ext = fs::path(path).extension().string();
  try {
    if (!cv::imencode(ext, image, bytes, params)) return Status::Error("cannot encode " + path);
  } catch (const cv::Exception& e) {
    return Status::Error("cannot encode " + path + ": " + e.what());
  }
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error("cannot write " + tmp);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return Status::Error("write failed (disk full?): " + path);
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return Status::Error("cannot rename " + tmp + ": " + ec.message());
  return Status::Ok();
}

Status WriteTextAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error("cannot write " + tmp);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return Status::Error("write failed (disk full?): " + path);
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return Status::Error("cannot rename " + tmp + ": " + ec.message());
  return Status::Ok();
}

bool IsFinishedImage(const std::string& path, int width, int height) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) == 0) return false;
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  return !m.empty() && m.cols == width && m.rows == height;
}

std::string Num(double v) { return ShortestDouble(v); }

std::string PoseValues(const Rigid3& pose, const std::string& sep) {
  const auto r = pose.RotationRowMajor();
  std::string s;
  for (int i = 0; i < 9; ++i) s += (i ? sep : "") + Num(r[i]);
  for (int i = 0; i < 3; ++i) s += sep + Num(pose.translation[i]);
  return s;
}

Status MakeDirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error("cannot create folder " + dir + ": " + ec.message());
  return Status::Ok();
}

std::string SafeName(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  if (s.empty() || s == "." || s == "..") return "unnamed";
  return s;
}

namespace {
std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

StatusOr<std::vector<std::string>> SequenceFileNames(const std::vector<std::pair<std::string, int64_t>>& sequences,
                                                     const std::string& prefix) {
  std::map<std::string, int> uses;
  for (const auto& seq : sequences) ++uses[Lower(SafeName(seq.first))];
  std::vector<std::string> names;
  std::map<std::string, std::string> taken;  // lower-case name -> sequence name
  for (const auto& seq : sequences) {
    std::string name = SafeName(seq.first);
    if (uses[Lower(name)] > 1) name += "_" + std::to_string(seq.second);
    const auto inserted = taken.emplace(Lower(name), seq.first);
    if (!inserted.second)
      return Status::Error("sequences '" + inserted.first->second + "' and '" + seq.first + "' would share " + prefix +
                           name + " in the export; rename one of them");
    names.push_back(prefix + name);
  }
  return names;
}

}  // namespace twinlabel::export_util
