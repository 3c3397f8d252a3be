#include "assets/pose_track.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace twinlabel {
namespace {

constexpr const char* kConvention = "OpenCV camera; X_cam = R * X_model + t";
// Largest image width or height a pose track may state (as for calibrations).
constexpr int64_t kMaxImageSide = 32768;

bool IsFiniteNumber(const nlohmann::json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

// Reads an array of `n` finite numbers, or a `rows` x `n/rows` nested array (row-major).
Status ReadNumbers(const nlohmann::json& v, size_t n, size_t rows, std::vector<double>* out) {
  out->clear();
  if (!v.is_array()) return Status::Error("expected an array of " + std::to_string(n) + " numbers");
  if (v.size() == n) {
    for (const auto& x : v) {
      if (!x.is_number()) return Status::Error("expected numbers, found " + std::string(x.type_name()));
      out->push_back(x.get<double>());
    }
  } else if (rows > 1 && v.size() == rows) {
    for (const auto& row : v) {
      if (!row.is_array() || row.size() != n / rows)
        return Status::Error("expected " + std::to_string(rows) + " rows of " + std::to_string(n / rows) + " numbers");
      for (const auto& x : row) {
        if (!x.is_number()) return Status::Error("expected numbers, found " + std::string(x.type_name()));
        out->push_back(x.get<double>());
      }
    }
  } else {
    return Status::Error("expected " + std::to_string(n) + " numbers, found " + std::to_string(v.size()));
  }
  for (double x : *out)
    if (!std::isfinite(x)) return Status::Error("contains NaN or infinity");
  return Status::Ok();
}

StatusOr<PoseTrackFrame> ParseFrame(const nlohmann::json& f, size_t position) {
  const std::string where = "frames[" + std::to_string(position) + "]";
  if (!f.is_object()) return Status::Error(where + ": expected an object {index, R, t}");
  if (!f.contains("index") || !f["index"].is_number_integer())
    return Status::Error(where + ": missing integer \"index\"");
  PoseTrackFrame frame;
  frame.index = f["index"].get<int64_t>();
  const std::string at = where + " (frame index " + std::to_string(frame.index) + ")";
  if (frame.index < 0) return Status::Error(at + ": negative frame index");
  if (!f.contains("R")) return Status::Error(at + ": missing \"R\" (9 numbers, row-major)");
  if (!f.contains("t")) return Status::Error(at + ": missing \"t\" (3 numbers, mm)");
  std::vector<double> r, t;
  if (Status s = ReadNumbers(f["R"], 9, 3, &r); !s.ok()) return s.WithContext(at + ": \"R\"");
  if (Status s = ReadNumbers(f["t"], 3, 1, &t); !s.ok()) return s.WithContext(at + ": \"t\"");
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  const double ortho_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (ortho_error > 1e-3) {
    std::ostringstream msg;
    msg << at << ": \"R\" is not a rotation (|R^T R - I| = " << ortho_error << ")";
    return Status::Error(msg.str());
  }
  if (R.determinant() < 0) return Status::Error(at + ": \"R\" is a reflection (det < 0), not a rotation");
  frame.cam_from_twin = Rigid3(R, Eigen::Vector3d(t[0], t[1], t[2]));
  for (auto it = f.begin(); it != f.end(); ++it)
    if (it.key() != "index" && it.key() != "R" && it.key() != "t") frame.extra[it.key()] = it.value();
  return frame;
}

}  // namespace

StatusOr<PoseTrack> ParsePoseTrack(const nlohmann::json& doc) {
  if (!doc.is_object()) return Status::Error("pose track: expected a JSON object");
  if (doc.contains("units")) {
    if (!doc["units"].is_string() || doc["units"].get<std::string>() != "mm")
      return Status::Error("pose track: \"units\" must be \"mm\", found " + doc["units"].dump());
  }
  if (!doc.contains("K")) return Status::Error("pose track: missing \"K\" (3x3 camera matrix)");
  std::vector<double> k;
  if (Status s = ReadNumbers(doc["K"], 9, 3, &k); !s.ok()) return s.WithContext("pose track: \"K\"");
  for (const char* key : {"width", "height"}) {
    if (!doc.contains(key) || !doc[key].is_number_integer() || doc[key].get<int64_t>() <= 0)
      return Status::Error(std::string("pose track: missing or non-positive integer \"") + key + "\"");
    if (doc[key].get<int64_t>() > kMaxImageSide)
      return Status::Error(std::string("pose track: \"") + key + "\" " + std::to_string(doc[key].get<int64_t>()) +
                           " is larger than " + std::to_string(kMaxImageSide) + " pixels");
  }
  std::vector<double> dist;
  if (doc.contains("dist") && !doc["dist"].is_null()) {
    const auto& d = doc["dist"];
    if (!d.is_array()) return Status::Error("pose track: \"dist\" must be an array");
    if (Status s = ReadNumbers(d, d.size(), 1, &dist); !s.ok()) return s.WithContext("pose track: \"dist\"");
  }
  Eigen::Matrix3d K;
  K << k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8];
  StatusOr<CameraModel> camera = CameraModel::FromK(K, doc["width"].get<int>(), doc["height"].get<int>(), dist);
  if (!camera.ok()) return camera.status().WithContext("pose track: camera");
  PoseTrack track;
  track.camera = *camera;
  if (doc.contains("fps")) {
    if (!IsFiniteNumber(doc["fps"]) || doc["fps"].get<double>() < 0)
      return Status::Error("pose track: \"fps\" must be a non-negative number");
    track.fps = doc["fps"].get<double>();
  }
  if (!doc.contains("frames") || !doc["frames"].is_array())
    return Status::Error("pose track: missing \"frames\" array");
  const auto& frames = doc["frames"];
  track.frames.reserve(frames.size());
  std::set<int64_t> seen;
  for (size_t i = 0; i < frames.size(); ++i) {
    StatusOr<PoseTrackFrame> frame = ParseFrame(frames[i], i);
    if (!frame.ok()) return frame.status().WithContext("pose track");
    if (!seen.insert(frame->index).second)
      return Status::Error("pose track: frame index " + std::to_string(frame->index) + " appears twice");
    track.frames.push_back(std::move(*frame));
  }
  // Unknown top-level keys (e.g. "gaps", "observed_contours") are kept, as a frame's are.
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const std::string& key = it.key();
    if (key != "K" && key != "width" && key != "height" && key != "fps" && key != "dist" && key != "units" &&
        key != "convention" && key != "frames")
      track.extra[key] = it.value();
  }
  return track;
}

StatusOr<PoseTrack> ReadPoseTrack(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open pose track: " + path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    return Status::Error(path + ": not valid JSON (" + e.what() + ")");
  }
  StatusOr<PoseTrack> track = ParsePoseTrack(doc);
  if (!track.ok()) return track.status().WithContext(path);
  return track;
}

namespace {

nlohmann::json FrameToJson(const PoseTrackFrame& f) {
  if (!f.cam_from_twin.IsValid())
    throw std::invalid_argument("PoseTrackToJson: frame " + std::to_string(f.index) + " has a non-finite pose");
  nlohmann::json j;
  j["index"] = f.index;
  const std::array<double, 9> r = f.cam_from_twin.RotationRowMajor();
  j["R"] = r;
  const Eigen::Vector3d& t = f.cam_from_twin.translation;
  j["t"] = {t.x(), t.y(), t.z()};
  if (f.extra.is_object())
    for (auto it = f.extra.begin(); it != f.extra.end(); ++it)
      if (!j.contains(it.key())) j[it.key()] = it.value();
  return j;
}

}  // namespace

nlohmann::json PoseTrackToJson(const PoseTrack& track) {
  const CameraModel& c = track.camera;
  nlohmann::json doc;
  doc["K"] = {{c.fx, 0.0, c.cx}, {0.0, c.fy, c.cy}, {0.0, 0.0, 1.0}};
  doc["width"] = c.width;
  doc["height"] = c.height;
  doc["fps"] = track.fps;
  if (c.HasDistortion()) doc["dist"] = c.Distortion();
  doc["units"] = "mm";
  doc["convention"] = kConvention;
  nlohmann::json frames = nlohmann::json::array();
  for (const PoseTrackFrame& f : track.frames) frames.push_back(FrameToJson(f));
  doc["frames"] = std::move(frames);
  if (track.extra.is_object())
    for (auto it = track.extra.begin(); it != track.extra.end(); ++it)
      if (!doc.contains(it.key())) doc[it.key()] = it.value();
  return doc;
}

Status WritePoseTrack(const std::string& path, const PoseTrack& track) {
  for (const PoseTrackFrame& f : track.frames)
    if (!f.cam_from_twin.IsValid())
      return Status::Error("pose track: frame " + std::to_string(f.index) + " has a NaN/inf or non-unit pose");
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) return Status::Error("cannot write pose track: " + path);
    // The bytes of PoseTrackToJson(track).dump(1), one frame at a time: the whole document and its text would
    // hold every frame twice more (about 2 KB per frame, 600 MB at 300,000 frames; bench_scale).
    PoseTrack head;
    head.camera = track.camera;
    head.fps = track.fps;
    head.extra = track.extra;
    const std::string text = PoseTrackToJson(head).dump(1);
    const std::string empty = "\n \"frames\": []";  // a top-level key: the only line that starts like this
    const size_t at = text.find(empty);
    if (at == std::string::npos || track.frames.empty()) {
      out << text;
    } else {
      out << text.substr(0, at + empty.size() - 1);
      for (size_t i = 0; i < track.frames.size(); ++i) {
        std::string frame = FrameToJson(track.frames[i]).dump(1);
        // Two levels deeper: strings in the dump hold no raw newline (JSON escapes it).
        std::string indented = "\n  ";
        indented.reserve(frame.size() + frame.size() / 8);
        for (char c : frame) {
          indented += c;
          if (c == '\n') indented += "  ";
        }
        out << indented << (i + 1 < track.frames.size() ? "," : "");
      }
      out << "\n ]" << text.substr(at + empty.size());
    }
    out << "\n";
    out.close();  // the last buffer is written here: a full disk shows up only after close
    if (!out) {
      std::remove(tmp.c_str());
      return Status::Error("write failed (disk full?): " + path);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return Status::Error("cannot replace " + path);
  return Status::Ok();
}

}  // namespace twinlabel
