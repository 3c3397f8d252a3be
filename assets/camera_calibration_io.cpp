// Writing calibration results: the YAML (atomically) and the coverage picture.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/camera_calibration.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

cv::Mat KOf(const CameraModel& c) { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1); }

// As calibration_io.cpp writes it: a 1 x N row, five zeros for no distortion.
cv::Mat DistRow(const CameraModel& c) {
  cv::Mat d = cv::Mat::zeros(1, c.num_dist == 0 ? 5 : c.num_dist, CV_64F);
  for (int i = 0; i < c.num_dist; ++i) d.at<double>(0, i) = c.dist[i];
  return d;
}

int FormatFor(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".xml") return cv::FileStorage::FORMAT_XML;
  if (ext == ".json") return cv::FileStorage::FORMAT_JSON;
  return cv::FileStorage::FORMAT_YAML;
}

std::string TempPathFor(const std::string& path) {
  const fs::path p(path);
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a chain of string additions here.
  std::string name = ".";
  name.append(p.filename().string());
  name.append(".tmp");
  name.append(std::to_string(::getpid()));
  return (p.parent_path() / name).string();
}

Status WriteTextAtomic(const std::string& path, const std::string& text) {
  const std::string temp = TempPathFor(path);
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Error("cannot write " + path + " (cannot create " + temp + ")");
    out << text;
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(temp, ignored);
      return Status::Error("cannot write " + path + " (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    return Status::Error("cannot write " + path + " (" + ec.message() + ")");
  }
  return Status::Ok();
}

void WriteViews(cv::FileStorage& fs, const std::string& prefix, const std::vector<ViewQuality>& views) {
  std::vector<double> rms;
  fs << prefix + "view_names" << "[";
  for (const ViewQuality& v : views) {
    if (!v.kept) continue;
    fs << v.name;
    rms.push_back(v.rms_px);
  }
  fs << "]";
  if (!rms.empty()) fs << prefix + "per_view_rms_px" << cv::Mat(rms, true);
}

void WriteCamera(cv::FileStorage& fs, const std::string& prefix, const MonoCalibrationResult& r) {
  fs << prefix + "camera_matrix" << KOf(r.camera);
  fs << prefix + "distortion_coefficients" << DistRow(r.camera);
}

void WriteFigures(cv::FileStorage& fs, const std::string& prefix, const MonoCalibrationResult& r) {
  fs << prefix + "rms_px" << r.rms_px;
  fs << prefix + "views_found" << r.views_found;
  fs << prefix + "views_used" << r.views_used;
  WriteViews(fs, prefix, r.views);
}

Status Finish(const std::string& path, cv::FileStorage& fs) {
  std::string text;
  try {
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write " + path + " (" + e.err + ")");
  }
  return WriteTextAtomic(path, text);
}

bool OpenMemory(const std::string& path, cv::FileStorage* fs) {
  return fs->open("calibration", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | FormatFor(path));
}

}  // namespace

Status WriteMonoCalibration(const std::string& path, const MonoCalibrationResult& result, const BoardSpec& spec) {
  if (Status s = result.camera.Validate(); !s.ok()) return s;
  try {
    cv::FileStorage fs;
    if (!OpenMemory(path, &fs)) return Status::Error("cannot write " + path);
    fs << "image_width" << result.camera.width;
    fs << "image_height" << result.camera.height;
    WriteCamera(fs, "", result);
    fs << "calibrated_by" << "twinlabel calibrate";
    fs << "board" << spec.ToString();
    WriteFigures(fs, "", result);
    return Finish(path, fs);
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write " + path + " (" + e.err + ")");
  }
}

Status WriteStereoCalibration(const std::string& path, const StereoCalibrationResult& result, const BoardSpec& spec) {
  if (Status s = result.left.camera.Validate(); !s.ok()) return s.WithContext("left camera");
  if (Status s = result.right.camera.Validate(); !s.ok()) return s.WithContext("right camera");
  try {
    cv::FileStorage fs;
    if (!OpenMemory(path, &fs)) return Status::Error("cannot write " + path);
    fs << "image_width" << result.left.camera.width;
    fs << "image_height" << result.left.camera.height;
    WriteCamera(fs, "", result.left);
    WriteCamera(fs, "right_", result.right);
    cv::Mat R, T = (cv::Mat_<double>(3, 1) << result.right_from_left.translation.x(),
                    result.right_from_left.translation.y(), result.right_from_left.translation.z());
    const Eigen::Matrix3d r = result.right_from_left.RotationMatrix();
    R = (cv::Mat_<double>(3, 3) << r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2));
    fs << "R" << R;
    fs << "T" << T;
    fs << "units" << "mm";
    fs << "baseline_mm" << result.baseline_mm;
    fs << "R1" << result.R1;
    fs << "R2" << result.R2;
    fs << "P1" << result.P1;
    fs << "P2" << result.P2;
    fs << "Q" << result.Q;
    fs << "calibrated_by" << "twinlabel calibrate";
    fs << "board" << spec.ToString();
    fs << "stereo_rms_px" << result.rms_px;
    fs << "pairs_found" << result.pairs_found;
    fs << "pairs_used" << result.pairs_used;
    WriteFigures(fs, "", result.left);
    WriteFigures(fs, "right_", result.right);
    return Finish(path, fs);
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write " + path + " (" + e.err + ")");
  }
}

cv::Mat DrawCoverage(cv::Size image_size, const std::vector<BoardView>& views,
                     const std::vector<ViewQuality>& quality) {
  cv::Mat canvas(image_size, CV_8UC3, cv::Scalar(32, 32, 32));
  const double diag = std::hypot(image_size.width, image_size.height);
  const int radius = std::max(2, static_cast<int>(std::lround(diag / 400)));
  const int thickness = std::max(1, static_cast<int>(std::lround(diag / 1000)));
  int kept = 0, dropped = 0;
  // Dropped views first, so that kept corners are drawn over them.
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < views.size() && i < quality.size(); ++i) {
      const bool is_kept = quality[i].kept;
      if ((pass == 0) == is_kept) continue;
      const std::vector<cv::Point2f>& pts = views[i].image_points;
      if (pts.empty()) continue;
      cv::Scalar colour(0, 0, 255);
      if (is_kept) {
        // Hues from orange to violet: red is for dropped views.
        cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(15 + (37 * kept) % 140, 200, 255)), bgr;
        cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
        const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
        colour = cv::Scalar(c[0], c[1], c[2]);
        ++kept;
      } else {
        ++dropped;
      }
      std::vector<cv::Point> hull_in, hull;
      for (const cv::Point2f& p : pts) hull_in.emplace_back(cv::Point(cvRound(p.x), cvRound(p.y)));
      cv::convexHull(hull_in, hull);
      cv::polylines(canvas, hull, true, colour, thickness, cv::LINE_AA);
      for (const cv::Point2f& p : pts) {
        const cv::Point c(cvRound(p.x), cvRound(p.y));
        if (is_kept) {
          cv::circle(canvas, c, radius, colour, cv::FILLED, cv::LINE_AA);
        } else {
          cv::line(canvas, c - cv::Point(radius, radius), c + cv::Point(radius, radius), colour, thickness);
          cv::line(canvas, c - cv::Point(radius, -radius), c + cv::Point(radius, -radius), colour, thickness);
        }
      }
    }
  }
  const double font = std::max(0.4, diag / 1600);
  const std::string legend = std::to_string(kept) + " kept views (colours), " + std::to_string(dropped) +
                             " dropped (red crosses)";
  cv::putText(canvas, legend, cv::Point(10, static_cast<int>(30 * font)), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(255, 255, 255), std::max(1, thickness), cv::LINE_AA);
  return canvas;
}

Status WriteImageAtomic(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  std::string ext = fs::path(path).extension().string();
  if (ext.empty()) ext = ".png";
  try {
    if (!cv::imencode(ext, image, bytes)) return Status::Error("cannot encode " + path);
  } catch (const cv::Exception& e) {
    return Status::Error("cannot encode " + path + " (" + e.err + ")");
  }
  return WriteTextAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace twinlabel
