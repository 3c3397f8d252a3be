#pragma once
// Small synthetic tracking scenes for tests: a solid-textured ellipsoid twin moving in front of a static textured
// background, rendered with the core rasterizer, optionally through lens distortion and with an occluding bar.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "assets/synth_texture.h"
#include "core/camera_model.h"
#include "core/mesh_primitives.h"
#include "core/rasterizer.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel::testing {

struct TrackingSceneOptions {
  int width = 320;
  int height = 256;
  double focal_px = 300.0;
  int frames = 151;
  // Motion speed multiplier: 1 = smooth, about 3 = fast.
  double speed = 1.0;
  bool distortion = false;
  // Frames [occluder_from, occluder_to] get a dark textured bar sweeping over the twin; -1 = none.
  int occluder_from = -1;
  int occluder_to = -1;
  uint32_t seed = 7;
  // Only frames [first_frame, frames) are rendered (frames[i - first_frame]); gt covers every frame.
  int first_frame = 0;
};

struct TrackingScene {
  CameraModel camera;
  PatientTwin twin;
  std::vector<Rigid3> gt;      // cam_from_twin per frame
  std::vector<cv::Mat> frames; // grey CV_8U, the camera's size (distorted when the camera has distortion)
};

inline Rigid3 SceneTrajectory(double t, double speed) {
  // t in frames; smooth rotations and translations, a few degrees and millimetres per second at 60 fps.
  const double u = speed * t / 60.0;
  const Eigen::Vector3d omega(0.25 * std::sin(0.9 * u), 0.3 * std::sin(0.6 * u + 0.5), 0.2 * std::sin(0.7 * u));
  const Eigen::Vector3d trans(12.0 * std::sin(0.8 * u), 8.0 * std::sin(0.5 * u + 1.0), 170.0 + 15.0 * std::sin(0.4 * u));
  const Eigen::Quaterniond base(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(omega.norm(), omega.normalized())) * base;
  return Rigid3(q, trans);
}

inline TrackingScene MakeTrackingScene(const TrackingSceneOptions& options) {
  TrackingScene scene;
  Eigen::Matrix3d K;
  K << options.focal_px, 0, (options.width - 1) / 2.0, 0, options.focal_px, (options.height - 1) / 2.0, 0, 0, 1;
  std::vector<double> dist;
  if (options.distortion) dist = {-0.25, 0.08, 0.001, -0.0015, 0.0};
  scene.camera = CameraModel::FromK(K, options.width, options.height, dist).value();
  TwinStructure organ;
  organ.name = "parenchyma";
  organ.role = StructureRole::kParenchyma;
  organ.mesh = MakeEllipsoid(Eigen::Vector3d(45.0, 28.0, 22.0), 24);
  scene.twin.structures.push_back(organ);
  const CameraModel pinhole = scene.camera.WithoutDistortion();

  cv::Mat background(options.height, options.width, CV_32F);
  for (int y = 0; y < options.height; ++y)
    for (int x = 0; x < options.width; ++x)
      background.at<float>(y, x) =
          0.25f + 0.12f * FractalNoise(Eigen::Vector3f(x / 25.0f, y / 25.0f, 0.5f), 3, options.seed + 1);

  cv::Mat map_x, map_y;
  if (options.distortion) {
    map_x.create(options.height, options.width, CV_32F);
    map_y.create(options.height, options.width, CV_32F);
    for (int y = 0; y < options.height; ++y)
      for (int x = 0; x < options.width; ++x) {
        const Eigen::Vector2d p = scene.camera.UndistortPixel(Eigen::Vector2d(x, y));
        map_x.at<float>(y, x) = static_cast<float>(p.x());
        map_y.at<float>(y, x) = static_cast<float>(p.y());
      }
  }

  const TriangleMesh& mesh = scene.twin.structures[0].mesh;
  for (int i = 0; i < options.frames; ++i) {
    const Rigid3 pose = SceneTrajectory(i, options.speed);
    scene.gt.push_back(pose);
    if (i < options.first_frame) continue;
    const RasterImage raster = Rasterize(pinhole, pose, scene.twin);
    cv::Mat image = background.clone();
    const Eigen::Matrix3d R = pose.RotationMatrix();
    for (int y = 0; y < raster.height; ++y) {
      for (int x = 0; x < raster.width; ++x) {
        const size_t at = static_cast<size_t>(y) * raster.width + x;
        if (raster.structure_id[at] < 0) continue;
        const Eigen::Vector3d p = *LiftPixel(raster, scene.twin, x, y);
        const auto& f = mesh.faces[static_cast<size_t>(raster.face_id[at])];
        const Eigen::Vector3d n = (mesh.positions[f[1]] - mesh.positions[f[0]])
                                      .cross(mesh.positions[f[2]] - mesh.positions[f[0]])
                                      .cast<double>()
                                      .normalized();
        const Eigen::Vector3d n_cam = R * n;
        const Eigen::Vector3d view = -(pose * p).normalized();
        const double shade = 0.45 + 0.55 * std::abs(n_cam.dot(view));
        const float tex = FractalNoise((p / 4.0).cast<float>(), 3, options.seed);
        image.at<float>(y, x) = static_cast<float>(shade * (0.55 + 0.4 * tex));
      }
    }
    if (i >= options.occluder_from && i <= options.occluder_to && options.occluder_from >= 0) {
      // A bar sweeping from left to right across the middle of the image, about a quarter of the width wide.
      const double s = static_cast<double>(i - options.occluder_from) /
                       std::max(1, options.occluder_to - options.occluder_from);
      const int cx = static_cast<int>(options.width * (0.2 + 0.6 * s));
      const int half = options.width / 8;
      for (int y = 0; y < options.height; ++y)
        for (int x = std::max(0, cx - half); x < std::min(options.width, cx + half); ++x)
          image.at<float>(y, x) =
              0.15f + 0.1f * FractalNoise(Eigen::Vector3f((x - cx) / 6.0f, y / 6.0f, 3.0f), 2, options.seed + 2);
    }
    // A little optical blur, as a real lens has; it also keeps the finest texture octave from aliasing.
    cv::GaussianBlur(image, image, cv::Size(0, 0), 0.7);
    if (options.distortion) {
      cv::Mat distorted;
      cv::remap(image, distorted, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      image = distorted;
    }
    cv::Mat grey;
    image.convertTo(grey, CV_8U, 255.0);
    scene.frames.push_back(grey);
  }
  return scene;
}

// Mean and max displacement (mm) of the twin's vertices between an estimated and the true pose.
inline Eigen::Vector2d VertexError(const PatientTwin& twin, const Rigid3& estimate, const Rigid3& truth) {
  double sum = 0, max = 0;
  size_t n = 0;
  for (const TwinStructure& s : twin.structures)
    for (const Eigen::Vector3f& v : s.mesh.positions) {
      const double e = ((estimate * v.cast<double>()) - (truth * v.cast<double>())).norm();
      sum += e;
      max = std::max(max, e);
      ++n;
    }
  return Eigen::Vector2d(n ? sum / n : 0.0, max);
}

}  // namespace twinlabel::testing
