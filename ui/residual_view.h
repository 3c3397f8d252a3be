#pragma once
// An orbit view of a mesh with per-vertex colours (the twin coloured by its distance to the shape prototype),
// drawn by the CPU rasterizer of core/rasterizer.h: a few hundred pixels square in milliseconds, and the same
// picture in tests as on screen.
#include <opencv2/core.hpp>

#include "core/mesh.h"

namespace twinlabel::ui {

struct OrbitView {
  double yaw_deg = 35.0;    // about the mesh's vertical (image y) axis
  double pitch_deg = 20.0;  // about the image x axis, after the yaw
  double zoom = 1.0;        // > 1 moves the camera closer
};

// Renders `mesh` (colors per vertex, or grey without) centred in a width x height BGRA image, seen from
// `view` with a head-light; the background is dark grey with alpha 255. An empty mesh gives the background.
cv::Mat RenderOrbitView(const TriangleMesh& mesh, const OrbitView& view, int width, int height);

// Changes the view by a mouse drag of (dx, dy) pixels (half a degree per pixel; pitch limited to +-89 degrees).
void OrbitByDrag(OrbitView& view, float dx, float dy);

}  // namespace twinlabel::ui
