#pragma once
// Contour alignment error: the outline of a twin structure projected at a pose against a contour an expert observed
// on the frame (the kidney study's "tumour contour alignment error"). The projected outline is the outer boundary
// of the structure's own silhouette (drawn alone, as the see-through overlay shows a tumour inside the parenchyma),
// in raw (distorted) video pixels with the first pixel's centre at (0, 0).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

struct ContourMetricsOptions {
  // The silhouette is rendered at this multiple of the video resolution (sub-pixel outline; cost grows with its
  // square, over the structure's bounding box only).
  int supersample = 4;
  // Both contours are resampled at this spacing (video px) before distances are taken.
  double sample_step_px = 0.25;
  // Outline points within this many px of the image border are where the image cuts the silhouette, not an edge of
  // the structure: they are not measured against the observed contour (they still count as projected outline).
  double border_px = 1.0;
  bool Check() const { return supersample >= 1 && supersample <= 16 && sample_step_px > 0 && border_px >= 0; }
};

// One closed polyline of a projected outline (raw video pixels) and which of its points lie on the image border.
struct OutlinePolyline {
  std::vector<Eigen::Vector2d> points;
  std::vector<bool> on_border;
};

// The outline of `structure` (index into twin.structures) at cam_from_twin: one closed polyline per connected
// region of its silhouette inside the image, largest first. Empty when the structure is not in view. Fails for a
// bad structure index, camera or options.
StatusOr<std::vector<OutlinePolyline>> ProjectStructureOutline(const CameraModel& camera, const PatientTwin& twin,
                                                               int structure, const Rigid3& cam_from_twin,
                                                               const ContourMetricsOptions& options = {});

// Distances between an observed contour and a projected outline. For a closed observed contour both directions
// count (mean symmetric distance = mean of the two directed means; Hausdorff = the larger directed maximum); an
// open polyline marks only part of the structure, so only the observed-to-projected direction counts.
struct ContourError {
  double mean_px = 0;
  double hausdorff_px = 0;
  double observed_to_projected_mean_px = 0;
  double projected_to_observed_mean_px = 0;  // 0 (unused) for an open observed polyline
  // The same in mm at the structure's depth (px * depth_mm / f, f the mean focal length in px).
  double mean_mm = 0;
  double hausdorff_mm = 0;
  double depth_mm = 0;  // z of the structure's vertex centroid in the camera frame
  bool symmetric = true;
  int observed_samples = 0;
  int projected_samples = 0;
};

// The distances between `observed` (raw video px, closed or open) and `projected`; depth_mm and focal_px give the
// mm figures. Fails when either contour is empty.
StatusOr<ContourError> CompareContours(const std::vector<Eigen::Vector2d>& observed, bool closed,
                                       const std::vector<OutlinePolyline>& projected, double depth_mm,
                                       double focal_px, const ContourMetricsOptions& options = {});

// ProjectStructureOutline of the structure named `structure` and CompareContours with `observed`. Fails for an
// unknown structure name (the message lists the twin's), an empty or too short observed contour (2 points open,
// 3 closed), a non-finite pose, or when the structure is not in view at the pose.
StatusOr<ContourError> ContourAlignmentError(const CameraModel& camera, const PatientTwin& twin,
                                             const std::string& structure, const Rigid3& cam_from_twin,
                                             const std::vector<Eigen::Vector2d>& observed, bool closed,
                                             const ContourMetricsOptions& options = {});

}  // namespace twinlabel
