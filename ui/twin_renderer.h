#pragma once
// OpenGL renderer of a patient twin seen by a camera, into an offscreen RGBA texture of the camera's image size
// (row 0 = top image row). Coincides with the CPU rasterizer of core/rasterizer.h (pinhole image of K).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel::ui {

// kSeeThrough: each structure drawn alone (its own depth test only) in `TwinRenderOptions::order`, blended with its
// opacity, so that the tumour and vessels inside the parenchyma show through it, as the AR review video
// (labelling/see_through_overlay.h) composites them.
enum class RenderMode { kSolid, kTransparent, kWireframe, kSilhouette, kSeeThrough };
const char* RenderModeName(RenderMode mode);

// Display settings of one structure (colour RGB 0-1, opacity 0-1 used in transparent mode).
struct StructureStyle {
  Eigen::Vector3f color = Eigen::Vector3f(0.8f, 0.3f, 0.3f);
  float opacity = 1.0f;
  bool visible = true;
};

struct TwinRenderOptions {
  RenderMode mode = RenderMode::kSolid;
  // One entry per structure; empty = the twin's own colours, opacities and visibility.
  std::vector<StructureStyle> styles;
  // Near plane (mm), same meaning as RasterOptions::near_mm. far_mm <= 0: from the twin's bounds.
  double near_mm = 1.0;
  double far_mm = 0.0;
  // Unlit flat colours (for masks); otherwise a head-light Lambert shading.
  bool flat = false;
  // kSeeThrough: the structures in drawing order (SeeThroughOrder of labelling/see_through_overlay.h: the
  // parenchyma first); empty = every structure by index.
  std::vector<int> order;
  // Silhouette contour thickness in pixels.
  int contour_px = 2;
  // Draw the coarse level of detail of structures that have one (over 100k faces: a tenth of them, by vertex
  // clustering), e.g. while the twin is being dragged; the full meshes otherwise.
  bool coarse = false;
  bool Check() const { return near_mm > 0 && contour_px >= 1; }
};

// Draws through its own framebuffer; needs a current GL 3.3 core context for its whole life.
class TwinRenderer {
 public:
  TwinRenderer();
  ~TwinRenderer();
  TwinRenderer(const TwinRenderer&) = delete;
  TwinRenderer& operator=(const TwinRenderer&) = delete;

  // Uploads the meshes of the twin (positions, normals) to the GPU; replaces any previous twin.
  void SetTwin(const PatientTwin& twin);
  size_t NumTriangles() const { return num_triangles_; }
  // Triangles drawn with TwinRenderOptions::coarse.
  size_t NumCoarseTriangles() const { return num_coarse_triangles_; }

  // Renders the pinhole image of camera (width x height) with cam_from_twin into target `slot` (each slot keeps
  // its own texture, e.g. the viewport and the film-strip thumbnails); the result stays in texture(slot).
  void Render(const CameraModel& camera, const Rigid3& cam_from_twin, const TwinRenderOptions& options,
              int slot = 0);
  // GL texture name of the last render of a slot (RGBA8, alpha 0 where nothing is drawn, nearest filtering).
  unsigned int texture(int slot = 0) const;
  int width(int slot = 0) const;
  int height(int slot = 0) const;
  // Reads the last render of a slot back: RGBA, width*height*4 bytes, row 0 = top image row.
  std::vector<uint8_t> ReadRgba(int slot = 0) const;
  // 0/255 mask of covered pixels (alpha > 0) of the last render of a slot, row-major.
  std::vector<uint8_t> ReadMask(int slot = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  size_t num_triangles_ = 0;
  size_t num_coarse_triangles_ = 0;
};

// Intersection over union of two 0/nonzero masks of the same size (1 when both are empty).
double MaskIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

}  // namespace twinlabel::ui
