#include "assets/bop_format.h"

#include "core/number_format.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

namespace twinlabel {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

StatusOr<json> ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    return Status::Error(path + ": not valid JSON (" + e.what() + ")");
  }
}

int KeyToId(const std::string& key, const std::string& path) {
  size_t used = 0;
  const int id = std::stoi(key, &used);
  if (used != key.size()) throw std::runtime_error(path + ": key '" + key + "' is not an integer");
  return id;
}

// Writes {"id": <compact value>, ...} with one entry per line, ids ascending.
Status WriteJsonLines(const std::string& path, const std::map<int, std::string>& entries) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot write " + path);
  out << "{";
  bool first = true;
  for (const auto& [id, value] : entries) {
    out << (first ? "\n  " : ",\n  ") << '"' << id << "\": " << value;
    first = false;
  }
  out << "\n}\n";
  out.close();
  if (!out) return Status::Error("write failed (disk full?): " + path);
  return Status::Ok();
}

json Box(const std::array<int, 4>& b) { return json::array({b[0], b[1], b[2], b[3]}); }

std::array<int, 4> ParseBox(const json& j) {
  std::array<int, 4> b{};
  for (int i = 0; i < 4; ++i) b[i] = j.at(i).get<int>();
  return b;
}

std::string Num(double v) { return ShortestDouble(v); }

std::string RowMajorText(const Rigid3& pose, const char* sep) {
  const auto r = pose.RotationRowMajor();
  std::string s;
  for (int i = 0; i < 9; ++i) s += (i ? sep : "") + Num(r[i]);
  return s;
}

std::string TranslationText(const Rigid3& pose, const char* sep) {
  return Num(pose.translation.x()) + sep + Num(pose.translation.y()) + sep + Num(pose.translation.z());
}

Rigid3 PoseFromJson(const json& R, const json& t) {
  std::array<double, 9> r{};
  for (int i = 0; i < 9; ++i) r[i] = R.at(i).get<double>();
  return Rigid3::FromRowMajor(r, Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
}

}  // namespace

std::string BopId(int id) {
  std::ostringstream s;
  s << std::setw(6) << std::setfill('0') << id;
  return s.str();
}

StatusOr<BopScene> ReadBopScene(const std::string& scene_dir) {
  BopScene scene;
  const std::string cam_path = (fs::path(scene_dir) / "scene_camera.json").string();
  const std::string gt_path = (fs::path(scene_dir) / "scene_gt.json").string();
  const std::string info_path = (fs::path(scene_dir) / "scene_gt_info.json").string();
  auto cam = ReadJson(cam_path);
  if (!cam.ok()) return cam.status();
  auto gt = ReadJson(gt_path);
  if (!gt.ok()) return gt.status();
  try {
    for (auto it = cam->begin(); it != cam->end(); ++it) {
      BopCamera c;
      const json& k = it.value().at("cam_K");
      for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = k.at(i).get<double>();
      c.depth_scale = it.value().value("depth_scale", 1.0);
      scene.camera[KeyToId(it.key(), cam_path)] = c;
    }
    for (auto it = gt->begin(); it != gt->end(); ++it) {
      auto& list = scene.gt[KeyToId(it.key(), gt_path)];
      for (const json& e : it.value())
        list.push_back({e.at("obj_id").get<int>(), PoseFromJson(e.at("cam_R_m2c"), e.at("cam_t_m2c"))});
    }
    if (fs::exists(info_path)) {
      auto info = ReadJson(info_path);
      if (!info.ok()) return info.status();
      for (auto it = info->begin(); it != info->end(); ++it) {
        auto& list = scene.gt_info[KeyToId(it.key(), info_path)];
        for (const json& e : it.value()) {
          BopGtInfo g;
          g.bbox_obj = ParseBox(e.at("bbox_obj"));
          g.bbox_visib = ParseBox(e.at("bbox_visib"));
          g.px_count_all = e.at("px_count_all").get<int>();
          g.px_count_valid = e.at("px_count_valid").get<int>();
          g.px_count_visib = e.at("px_count_visib").get<int>();
          g.visib_fract = e.at("visib_fract").get<double>();
          list.push_back(g);
        }
      }
    }
  } catch (const std::exception& e) {
    return Status::Error(scene_dir + ": malformed BOP scene (" + e.what() + ")");
  }
  return scene;
}

Status WriteBopScene(const std::string& scene_dir, const BopScene& scene) {
  std::error_code ec;
  fs::create_directories(scene_dir, ec);
  if (ec) return Status::Error("cannot create " + scene_dir + ": " + ec.message());
  std::map<int, std::string> cam, gt, info;
  for (const auto& [id, c] : scene.camera) {
    std::string k;
    for (int i = 0; i < 9; ++i) k += (i ? ", " : "") + Num(c.K(i / 3, i % 3));
    cam[id] = "{\"cam_K\": [" + k + "], \"depth_scale\": " + Num(c.depth_scale) + "}";
  }
  for (const auto& [id, list] : scene.gt) {
    std::string s = "[";
    for (size_t i = 0; i < list.size(); ++i) {
      s += (i ? ", " : "") + std::string("{\"cam_R_m2c\": [") + RowMajorText(list[i].cam_from_model, ", ") +
           "], \"cam_t_m2c\": [" + TranslationText(list[i].cam_from_model, ", ") +
           "], \"obj_id\": " + std::to_string(list[i].obj_id) + "}";
    }
    gt[id] = s + "]";
  }
  for (const auto& [id, list] : scene.gt_info) {
    json arr = json::array();
    for (const BopGtInfo& g : list) {
      json e;
      e["bbox_obj"] = Box(g.bbox_obj);
      e["bbox_visib"] = Box(g.bbox_visib);
      e["px_count_all"] = g.px_count_all;
      e["px_count_valid"] = g.px_count_valid;
      e["px_count_visib"] = g.px_count_visib;
      e["visib_fract"] = g.visib_fract;
      arr.push_back(e);
    }
    info[id] = arr.dump();
  }
  if (Status s = WriteJsonLines((fs::path(scene_dir) / "scene_camera.json").string(), cam); !s.ok()) return s;
  if (Status s = WriteJsonLines((fs::path(scene_dir) / "scene_gt.json").string(), gt); !s.ok()) return s;
  if (!scene.gt_info.empty())
    if (Status s = WriteJsonLines((fs::path(scene_dir) / "scene_gt_info.json").string(), info); !s.ok()) return s;
  return Status::Ok();
}

StatusOr<std::map<int, BopModelInfo>> ReadBopModelsInfo(const std::string& path) {
  auto doc = ReadJson(path);
  if (!doc.ok()) return doc.status();
  std::map<int, BopModelInfo> out;
  try {
    for (auto it = doc->begin(); it != doc->end(); ++it) {
      const json& e = it.value();
      BopModelInfo m;
      m.diameter = e.at("diameter").get<double>();
      m.min = {e.at("min_x").get<double>(), e.at("min_y").get<double>(), e.at("min_z").get<double>()};
      m.size = {e.at("size_x").get<double>(), e.at("size_y").get<double>(), e.at("size_z").get<double>()};
      out[KeyToId(it.key(), path)] = m;
    }
  } catch (const std::exception& e) {
    return Status::Error(path + ": malformed models_info (" + e.what() + ")");
  }
  return out;
}

Status WriteBopModelsInfo(const std::string& path, const std::map<int, BopModelInfo>& info) {
  std::map<int, std::string> entries;
  for (const auto& [id, m] : info) {
    entries[id] = "{\"diameter\": " + Num(m.diameter) + ", \"min_x\": " + Num(m.min.x()) + ", \"min_y\": " +
                  Num(m.min.y()) + ", \"min_z\": " + Num(m.min.z()) + ", \"size_x\": " + Num(m.size.x()) +
                  ", \"size_y\": " + Num(m.size.y()) + ", \"size_z\": " + Num(m.size.z()) + "}";
  }
  return WriteJsonLines(path, entries);
}

BopModelInfo ComputeBopModelInfo(const TriangleMesh& mesh) {
  BopModelInfo info;
  if (mesh.positions.empty()) return info;
  const BoundingBox box = mesh.Bounds();
  info.min = box.min;
  info.size = box.Size();
  std::vector<Eigen::Vector3d> candidates;
  if (mesh.positions.size() <= 4000) {
    for (const auto& p : mesh.positions) candidates.push_back(p.cast<double>());
  } else {
    // A diameter's endpoints are extreme along the line joining them; collect extremes over many directions.
    const int kDirections = 2000;
    std::vector<char> taken(mesh.positions.size(), 0);
    const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
    for (int d = 0; d < kDirections; ++d) {
      const double z = 1.0 - 2.0 * (d + 0.5) / kDirections, r = std::sqrt(1.0 - z * z);
      const Eigen::Vector3f dir(static_cast<float>(r * std::cos(golden * d)), static_cast<float>(r * std::sin(golden * d)),
                                static_cast<float>(z));
      size_t best_hi = 0, best_lo = 0;
      float hi = -1e30f, lo = 1e30f;
      for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const float v = dir.dot(mesh.positions[i]);
        if (v > hi) { hi = v; best_hi = i; }
        if (v < lo) { lo = v; best_lo = i; }
      }
      for (size_t i : {best_hi, best_lo})
        if (!taken[i]) { taken[i] = 1; candidates.push_back(mesh.positions[i].cast<double>()); }
    }
  }
  double best = 0;
  for (size_t i = 0; i < candidates.size(); ++i)
    for (size_t j = i + 1; j < candidates.size(); ++j) best = std::max(best, (candidates[i] - candidates[j]).squaredNorm());
  info.diameter = std::sqrt(best);
  return info;
}

Status WriteBopCameraJson(const std::string& path, const Eigen::Matrix3d& K, int width, int height,
                          double depth_scale) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot write " + path);
  out << "{\n  \"cx\": " << Num(K(0, 2)) << ",\n  \"cy\": " << Num(K(1, 2)) << ",\n  \"depth_scale\": "
      << Num(depth_scale) << ",\n  \"fx\": " << Num(K(0, 0)) << ",\n  \"fy\": " << Num(K(1, 1))
      << ",\n  \"height\": " << height << ",\n  \"width\": " << width << "\n}\n";
  out.close();
  return out ? Status::Ok() : Status::Error("write failed (disk full?): " + path);
}

Status WriteBop19Csv(const std::string& path, const std::vector<Bop19Result>& rows) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error("cannot write " + path);
  out << "scene_id,im_id,obj_id,score,R,t,time\n";
  for (const Bop19Result& r : rows) {
    out << r.scene_id << ',' << r.im_id << ',' << r.obj_id << ',' << Num(r.score) << ','
        << RowMajorText(r.cam_from_model, " ") << ',' << TranslationText(r.cam_from_model, " ") << ','
        << Num(r.time_s) << '\n';
  }
  out.close();
  return out ? Status::Ok() : Status::Error("write failed (disk full?): " + path);
}

StatusOr<std::vector<Bop19Result>> ReadBop19Csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open " + path);
  std::string line;
  std::getline(in, line);
  if (line.rfind("scene_id,im_id,obj_id,score,R,t,time", 0) != 0)
    return Status::Error(path + ": not a BOP19 results CSV (header must be scene_id,im_id,obj_id,score,R,t,time)");
  std::vector<Bop19Result> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    if (cols.size() != 7) return Status::Error(path + ":" + std::to_string(line_no) + ": expected 7 columns");
    try {
      Bop19Result r;
      r.scene_id = std::stoi(cols[0]);
      r.im_id = std::stoi(cols[1]);
      r.obj_id = std::stoi(cols[2]);
      r.score = std::stod(cols[3]);
      std::array<double, 9> R{};
      std::stringstream rs(cols[4]), ts(cols[5]);
      for (double& v : R)
        if (!(rs >> v)) throw std::runtime_error("R needs 9 values");
      Eigen::Vector3d t;
      for (int i = 0; i < 3; ++i)
        if (!(ts >> t[i])) throw std::runtime_error("t needs 3 values");
      r.cam_from_model = Rigid3::FromRowMajor(R, t);
      r.time_s = std::stod(cols[6]);
      rows.push_back(r);
    } catch (const std::exception& e) {
      return Status::Error(path + ":" + std::to_string(line_no) + ": " + e.what());
    }
  }
  return rows;
}

}  // namespace twinlabel
