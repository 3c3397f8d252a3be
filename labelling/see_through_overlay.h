#pragma once
// The AR review's see-through overlay: every drawn structure by its OWN silhouette (rendered alone), so that the
// tumour and vessels inside the parenchyma show through it, each blended with its opacity (the twin's, or an
// override per structure name) and outlined; the observed contours of the frame on top; a small legend.
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "labelling/observed_contour.h"
#include "labelling/overlay_compositor.h"

namespace twinlabel {

// Parses "STRUCTURE=A,STRUCTURE=A" (A in [0, 1]) into overrides; an error names the bad entry.
StatusOr<std::map<std::string, float>> ParseOpacityOverrides(const std::string& text);

// A copy of the twin for display: opacities replaced by `overrides` (by name). Fails on a name the twin lacks.
StatusOr<PatientTwin> TwinWithOpacities(const PatientTwin& twin, const std::map<std::string, float>& overrides);

// The order structures are drawn in: the parenchyma first, then the others by index (of `structures`, or every
// visible structure when empty).
std::vector<int> SeeThroughOrder(const PatientTwin& twin, const std::vector<int>& structures);

// Draws each structure of `order` alone at cam_from_twin with `pinhole` (the undistorted frame's camera) onto the
// 8-bit BGR undistorted frame, in that order, with CompositeOverlay's fill and outline. `raster` is scratch.
void CompositeSeeThrough(const CameraModel& pinhole, const Rigid3& cam_from_twin, const PatientTwin& twin,
                         const std::vector<int>& order, const OverlayStyle& style, RasterImage* raster, cv::Mat& bgr);

// Draws observed contours (raw video pixels of `camera`) onto the undistorted frame, in their structure's colour
// (white for a name the twin lacks), dashed-free 1 px lines with a dark edge.
void DrawObservedContours(const std::vector<ObservedContour>& contours, const CameraModel& camera,
                          const PatientTwin& twin, cv::Mat& bgr);

// A legend at the bottom right: a colour box, the name and the opacity of each structure of `order`.
void DrawLegend(const PatientTwin& twin, const std::vector<int>& order, cv::Mat& bgr);

}  // namespace twinlabel
