#pragma once
// CPU rasterizer of a patient twin seen by a camera. It renders the pinhole image of the camera's K (no
// distortion); pixel centres are at integer coordinates, consistent with CameraModel::ProjectPinhole.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

struct RasterOptions {
  // Fill colour_rgb with shaded (or textured, when a TextureFn is given) colour.
  bool want_color = false;
  // Skip triangles facing away from the camera. Off: both sides are drawn (open meshes stay visible).
  bool cull_backfaces = false;
  // Structures drawn; empty = all visible structures.
  std::vector<int> structures;
  // Near plane (mm); triangles with any vertex nearer are clipped away.
  double near_mm = 1.0;
};

// Per-pixel buffers, row-major, width*height each.
struct RasterImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;             // z in the camera frame (mm); +inf where nothing is drawn
  std::vector<int16_t> structure_id;    // index into PatientTwin::structures; -1 where nothing is drawn
  std::vector<int32_t> face_id;         // face index within the structure; -1 where nothing is drawn
  std::vector<Eigen::Vector2f> bary;    // barycentric (b1, b2) of the pixel centre; b0 = 1 - b1 - b2
  std::vector<uint8_t> color_rgb;       // 3 bytes per pixel when RasterOptions::want_color

  bool Covered(int x, int y) const { return structure_id[static_cast<size_t>(y) * width + x] >= 0; }
  // Number of pixels covered by a structure (all structures when -1).
  size_t CountPixels(int structure = -1) const;
  // 0/255 mask of a structure (all when -1).
  std::vector<uint8_t> Mask(int structure = -1) const;
};

// Renders the twin with cam_from_twin. Depth test per pixel; ties broken by lower structure index.
RasterImage Rasterize(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                      const RasterOptions& options = {});

// The twin-frame point under pixel (x, y) from the face id and barycentrics, or nullopt where uncovered.
std::optional<Eigen::Vector3d> LiftPixel(const RasterImage& image, const PatientTwin& twin, int x, int y);

}  // namespace twinlabel
