#pragma once
// The twin rendered at a pose, as tracking needs it: a feature mask in the raw (distorted) video image, exact
// lifting of raw pixels to twin points, and visibility tests for twin points. Renders at reduced resolution.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/camera_model.h"
#include "core/rasterizer.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

struct TwinViewOptions {
  // Render resolution relative to the video (0.5: half width and height). Lifting stays exact at any scale.
  double raster_scale = 0.5;
  // The feature mask is the twin's silhouette eroded by this many video pixels (keeps features off the rim).
  int erode_px = 6;
  // Pixels at the image border excluded from the mask (0: off).
  int image_margin_px = 0;
  // A twin point is visible when its depth is within this of the rendered depth (mm), plus depth_tolerance_ratio*z.
  double depth_tolerance_mm = 2.0;
  double depth_tolerance_ratio = 0.01;
  // Structures rendered (indices into PatientTwin::structures); empty = all visible ones.
  std::vector<int> structures;
  bool Check() const;
};

class TwinView {
 public:
  // The camera is the video's camera (with its distortion); the twin must outlive the view.
  TwinView(const CameraModel& camera, const PatientTwin& twin, const TwinViewOptions& options = {});

  // Renders the twin at cam_from_twin; the queries below refer to the last rendered pose.
  void Render(const Rigid3& cam_from_twin);
  // Skip back faces from now on when every rendered structure is closed and wound outward
  // (TriangleMesh::IsClosedOutward): they then lie behind front faces, so every pixel's nearest surface, and with it
  // every query below, is the same. A rendering in which the near plane cut or dropped faces (the camera at or
  // inside the twin) is redone with both sides. Returns whether culling is on. For views rendered many times at
  // full resolution (the contour snap: about a quarter less CPU per proposal).
  bool EnableBackfaceCulling();
  // Render ids and the scan's interpolated depth only, without the per-pixel ray intersection
  // (RasterOptions::exact_resolve off): the mask and the lifts are the same (a lift intersects the ray with the face
  // itself and uses the rendered depth only as a tolerance check), visibility tests differ by float rounding of the
  // depth. For views rendered many times for their silhouette (the contour snap).
  void SkipExactResolve() { raster_options_.exact_resolve = false; }
  const Rigid3& pose() const { return pose_; }
  // Covered video pixels at the last pose (in the rendered pinhole image, scaled back to video pixels).
  double CoveredPixels() const;

  // 0/255 CV_8U mask of the video's size (raw, distorted geometry): where features may be detected.
  cv::Mat FeatureMask() const;
  // The same into *mask, whose buffer is reused when it has the video's size and CV_8U (no allocation per
  // rendering: for views rendered many times); *box (optional) gets a rectangle outside which the mask is 0.
  // Only the part of the lens map that can reach the rendered pixels is remapped.
  void FeatureMaskInto(cv::Mat* mask, cv::Rect* box = nullptr) const;
  // The twin point seen at a raw video pixel: the camera ray intersected with the rendered triangle.
  std::optional<Eigen::Vector3d> Lift(const cv::Point2f& raw_pixel) const;
  // Lift, with the unit normal of the triangle hit (twin frame).
  struct SurfacePoint {
    Eigen::Vector3d p_in_twin;
    Eigen::Vector3d normal_in_twin;
  };
  std::optional<SurfacePoint> LiftSurface(const cv::Point2f& raw_pixel) const;
  // Whether a twin point is in the image and not hidden by the twin itself at the last pose.
  bool Visible(const Eigen::Vector3d& p_in_twin) const;
  // Fraction of sampled twin vertices (up to 512) that project into the video image at a pose (z > 0).
  double InViewFraction(const Rigid3& cam_from_twin) const;

 private:
  CameraModel camera_;     // video camera (distorted)
  CameraModel pinhole_;    // same K without distortion
  CameraModel raster_camera_;
  const PatientTwin& twin_;
  TwinViewOptions options_;
  RasterOptions raster_options_;
  RasterImage raster_;
  Rigid3 pose_;
  bool rendered_ = false;
  cv::Mat raw_to_raster_x_, raw_to_raster_y_;  // raster-resolution map from raw geometry to raster pixels
  cv::Mat raw_to_raster_nearest_;              // the same rounded to pixels (CV_16SC2): a faster nearest remap
  mutable cv::Mat pinhole_mask_, raw_small_;   // FeatureMaskInto's intermediate images, reused
  // The lens map in tiles of kMapTile x kMapTile raster pixels: each tile's range of raster pixel coordinates
  // (x0 > x1 where the map has no finite value), so FeatureMaskInto remaps only tiles that can see the twin.
  static constexpr int kMapTile = 16;
  struct MapTile {
    float x0, x1, y0, y1;
  };
  int map_tiles_x_ = 0, map_tiles_y_ = 0;
  std::vector<MapTile> map_tiles_;
  std::vector<Eigen::Vector3d> samples_;
};

}  // namespace twinlabel
