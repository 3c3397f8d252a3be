#pragma once
// The BOP 6D-pose benchmark format (scenewise layout): scene_camera.json, scene_gt.json, scene_gt_info.json,
// models_info.json, camera.json, and the BOP19 results CSV. Rotations row-major (cam_R_m2c), translations in mm.
#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

struct BopCamera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // cam_K
  double depth_scale = 1.0;
};

struct BopGt {
  int obj_id = 0;
  Rigid3 cam_from_model;  // cam_R_m2c, cam_t_m2c (mm)
};

// Per-object image statistics; boxes are [x, y, width, height] in pixels, [-1,-1,-1,-1] when empty.
struct BopGtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};
  int px_count_all = 0;
  int px_count_valid = 0;
  int px_count_visib = 0;
  double visib_fract = 0.0;
};

// One scene folder; maps are keyed by image id.
struct BopScene {
  std::map<int, BopCamera> camera;
  std::map<int, std::vector<BopGt>> gt;
  std::map<int, std::vector<BopGtInfo>> gt_info;  // may be empty when the file is absent
};

struct BopModelInfo {
  double diameter = 0;  // largest distance between two vertices (mm)
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

// One row of a BOP19 results CSV: scene_id,im_id,obj_id,score,R,t,time (R row-major, space separated).
struct Bop19Result {
  int scene_id = 0;
  int im_id = 0;
  int obj_id = 0;
  double score = 1.0;
  Rigid3 cam_from_model;
  double time_s = -1.0;
};

// Reads scene_camera.json, scene_gt.json and (when present) scene_gt_info.json from a scene folder.
StatusOr<BopScene> ReadBopScene(const std::string& scene_dir);
// Writes the three files of a scene with integer-string keys in ascending image order, one image per line.
Status WriteBopScene(const std::string& scene_dir, const BopScene& scene);

StatusOr<std::map<int, BopModelInfo>> ReadBopModelsInfo(const std::string& path);
Status WriteBopModelsInfo(const std::string& path, const std::map<int, BopModelInfo>& info);
// Diameter (exact up to 4000 vertices, else over extreme-point candidates in 2000 directions), min and size.
BopModelInfo ComputeBopModelInfo(const TriangleMesh& mesh);

// camera.json of a dataset: fx, fy, cx, cy, width, height, depth_scale.
Status WriteBopCameraJson(const std::string& path, const Eigen::Matrix3d& K, int width, int height,
                          double depth_scale = 1.0);

Status WriteBop19Csv(const std::string& path, const std::vector<Bop19Result>& rows);
StatusOr<std::vector<Bop19Result>> ReadBop19Csv(const std::string& path);

// "000042" style names used for scene folders and image files.
std::string BopId(int id);

}  // namespace twinlabel
