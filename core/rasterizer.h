#pragma once
// CPU rasterizer of a patient twin seen by a camera. It renders the pinhole image of the camera's K: lens
// distortion is ignored (render with the undistorted image, or remap the result through the lens model yourself).
// Pixel centres are at integer coordinates, consistent with CameraModel::ProjectPinhole; a pixel is covered when
// its centre is inside a triangle (top-left rule on edges, so shared edges are drawn exactly once).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

// Colour (RGB 0-1) of a structure's surface at texture coordinate uv; used for meshes that have uvs. It must not
// call the rasterizer itself (rendering keeps per-thread scratch buffers); different threads may render at once.
using TextureFn = std::function<Eigen::Vector3f(int structure, const Eigen::Vector2f& uv)>;

struct RasterOptions {
  // Fill colour_rgb with shaded (or textured, when a TextureFn is given) colour. Base colour: texture (mesh with
  // uvs), else per-vertex colours, else the structure colour; times ambient + (1 - ambient) |cos| of a headlight.
  bool want_color = false;
  // Skip triangles facing away from the camera. Off: both sides are drawn (open meshes stay visible).
  bool cull_backfaces = false;
  // Structures drawn (indices into PatientTwin::structures, drawn even when not visible); empty = all visible.
  std::vector<int> structures;
  // Near plane (mm); triangles crossing it are clipped (only the part at z >= near_mm is drawn), triangles
  // entirely nearer are dropped.
  double near_mm = 1.0;
  // Share of unshaded light in the colour, in [0, 1].
  float ambient = 0.3f;
  // Optional texture lookup for want_color.
  TextureFn texture;
  // Off: the per-pixel ray intersection is skipped (for masks and ids): depth is 1 / the scan's interpolated w
  // (the same surface, to float rounding), bary is left empty and want_color is not allowed. RasterizeInto only.
  bool exact_resolve = true;

  // near_mm positive and finite, ambient in [0, 1], no colour without the exact resolve.
  bool Check() const;
};

// Counts from one rendering (faces of the drawn structures).
struct RasterStats {
  size_t faces = 0;          // faces considered
  size_t faces_culled = 0;   // back faces skipped (cull_backfaces)
  size_t faces_behind = 0;   // entirely nearer than the near plane
  size_t faces_clipped = 0;  // crossing the near plane, drawn clipped
  size_t pixels_written = 0; // depth-test passes, overdraw included
};

// Per-pixel buffers, row-major, width*height each.
struct RasterImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;             // z in the camera frame (mm); +inf where nothing is drawn
  std::vector<int16_t> structure_id;    // index into PatientTwin::structures; -1 where nothing is drawn
  std::vector<int32_t> face_id;         // face index within the structure; -1 where nothing is drawn
  std::vector<Eigen::Vector2f> bary;    // barycentric (b1, b2) of the pixel centre; b0 = 1 - b1 - b2 (empty
                                        // when RasterOptions::exact_resolve is off)
  std::vector<uint8_t> color_rgb;       // 3 bytes per pixel when RasterOptions::want_color
  RasterStats stats;

  bool Covered(int x, int y) const { return structure_id[static_cast<size_t>(y) * width + x] >= 0; }
  // Number of pixels covered by a structure (all structures when -1).
  size_t CountPixels(int structure = -1) const;
  // 0/255 mask of a structure (all when -1).
  std::vector<uint8_t> Mask(int structure = -1) const;
};

// Renders the twin with cam_from_twin. Depth test per pixel; ties broken by lower structure index. Depth and
// barycentrics are exact (perspective-correct) at the pixel centre: the ray through it meets the face there.
// Throws std::invalid_argument for an invalid camera or options, std::out_of_range for bad indices.
RasterImage Rasterize(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                      const RasterOptions& options = {});

// Rasterize into an existing image, reusing its buffers when the size is unchanged: use this per video frame
// (a fresh image costs about 6 MB of new pages at 640x512).
void RasterizeInto(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                   const RasterOptions& options, RasterImage* image);

// Fast path: only the depth buffer (z in the camera frame, mm; +inf where nothing is drawn), row-major
// width * height, with the same coverage as Rasterize (want_color and texture are ignored).
std::vector<float> RenderDepth(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                               const RasterOptions& options = {});
// RenderDepth into an existing buffer (resized to width * height, capacity reused).
void RenderDepthInto(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                     const RasterOptions& options, std::vector<float>* depth);

// How much of one structure is seen: its pixels in the full rendering (others in front hide it) against its
// pixels when drawn alone. fraction = visible / unoccluded, 0 when it is not in the image at all.
struct StructureVisibility {
  size_t visible_pixels = 0;
  size_t unoccluded_pixels = 0;
  double fraction = 0;
};
StructureVisibility ComputeVisibility(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                                      int structure, const RasterOptions& options = {});

// The twin-frame point under pixel (x, y) from the face id and barycentrics, or nullopt where uncovered or
// outside the image. The twin must be the one that was rendered.
std::optional<Eigen::Vector3d> LiftPixel(const RasterImage& image, const PatientTwin& twin, int x, int y);

}  // namespace twinlabel
