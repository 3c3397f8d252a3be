#pragma once
// CPU compositing of the twin overlay onto a video frame for AR review videos and thumbnails: per-structure
// colour blended with its opacity, and/or the silhouette contour surgeons use to judge a registration.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/rasterizer.h"
#include "core/twin.h"

namespace twinlabel {

struct OverlayStyle {
  bool fill = true;          // blend structure colours with their opacity
  bool contour = true;       // draw the outline of each structure's visible region
  int contour_px = 2;        // outline thickness
  float opacity_scale = 1.f; // multiplies every structure's opacity
};

// Draws `raster` (rendered with the frame's undistorted camera) onto the 8-bit BGR frame in place.
void CompositeOverlay(const RasterImage& raster, const PatientTwin& twin, const OverlayStyle& style, cv::Mat& bgr);

// Burns text lines at the top-left with a dark backing box; a non-empty banner is drawn red across the bottom.
void DrawCaption(cv::Mat& bgr, const std::vector<std::string>& lines, const std::string& banner);

}  // namespace twinlabel
