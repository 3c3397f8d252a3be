#pragma once
// Contour-guided registration: moves cam_from_twin so that the projected outlines of named structures fit
// contours observed on the frame (tracking/contour_metrics.h). Each round renders each structure's outline at the
// current pose, takes the structure's vertices that project onto it (points of the contour generator), and runs
// damped Gauss-Newton on the 6-DoF pose over their robust point-to-line distances to the observed polylines, in the
// undistorted (pinhole) image.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/contour_metrics.h"

namespace twinlabel {

// One observed contour (raw video pixels) of a named structure.
struct StructureContour {
  std::string structure;
  std::vector<Eigen::Vector2d> points_px;
  bool closed = true;
};

struct ContourRegistrationOptions {
  int rounds = 40;                 // outline renderings (each followed by one damped Gauss-Newton step)
  double rim_px = 1.0;              // a vertex within this of the projected outline is a contour-generator point
  double huber_px = 2.0;            // robust loss scale
  double max_distance_px = 60.0;    // rim points farther than this from the observed contour are not used
  double damping = 1e-3;            // Levenberg-Marquardt lambda relative to the diagonal
  double min_translation_step = 0.002;  // stop when a round moves less than both (mm, rad)
  double min_rotation_step = 2e-5;
  ContourMetricsOptions outline;    // how the outlines are rendered and measured
  bool Check() const {
    return rounds >= 1 && rim_px > 0 && huber_px > 0 && max_distance_px > 0 && damping >= 0 && outline.Check();
  }
};

struct ContourRegistrationResult {
  Rigid3 cam_from_twin;
  int rounds = 0;
  bool converged = false;
  int points = 0;              // rim points used in the last round
  double mean_px_before = 0;   // mean contour error (ContourAlignmentError, averaged over the contours) at the start
  double mean_px = 0;          // the same at the result
};

// Registers from init. Fails on an unknown structure, an empty contour, or when no rim point lies near the observed
// contours at the start.
StatusOr<ContourRegistrationResult> RegisterToContours(const CameraModel& camera, const PatientTwin& twin,
                                                       const Rigid3& init_cam_from_twin,
                                                       const std::vector<StructureContour>& contours,
                                                       const ContourRegistrationOptions& options = {});

}  // namespace twinlabel
