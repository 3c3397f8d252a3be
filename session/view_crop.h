#pragma once
// GL-free math of the viewport's crop-to-twin view: the image region the twin covers at a pose, and the zoom and pan
// that show that region (with a margin) filling the canvas. Pixels of the pinhole image; canvas in screen pixels.
#include <optional>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

struct PixelBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // x0 <= x1, y0 <= y1
};

// Bounding box of the visible structures' vertices in front of the camera (at most max_points sampled evenly),
// clipped to the image; nullopt when nothing projects into it.
std::optional<PixelBox> ProjectedTwinBox(const PatientTwin& twin, const Rigid3& cam_from_twin,
                                         const CameraModel& pinhole, size_t max_points = 20000);

struct ViewFit {
  float zoom = 1;             // screen pixels per image pixel
  float pan_x = 0, pan_y = 0;  // screen offset of the image's top-left corner from the canvas corner
};

// Zoom and pan that centre `box` grown by margin (fraction of its size on each side) in the canvas; zoom is capped
// at max_zoom so that a tiny region does not blow up to a few pixels.
ViewFit FitBoxInCanvas(const PixelBox& box, float canvas_w, float canvas_h, double margin = 0.15,
                       float max_zoom = 8.0f);

}  // namespace twinlabel
