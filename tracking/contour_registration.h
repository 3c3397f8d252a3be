#pragma once
// Contour-guided registration: moves cam_from_twin so that the projected outlines of named structures fit
// contours observed on the frame (tracking/contour_metrics.h). Each round renders each structure's outline at the
// current pose, takes the structure's vertices that project onto it (points of the contour generator), and runs
// Levenberg-Marquardt on the 6-DoF pose over their robust point-to-line distances to the observed polylines, in the
// undistorted (pinhole) image. Optionally (edge_weight > 0, with the frame's image) the same steps also pull the
// twin's projected silhouette onto the image's edges: the silhouette-to-edge matches of the contour snap
// (tracking/silhouette_edges.h), refreshed every round, add their robust point-to-edge distances to the same normal
// equations.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/contour_metrics.h"
#include "tracking/contour_snap.h"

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
  double damping = 1e-3;            // Levenberg-Marquardt lambda relative to the diagonal (the least: a round that
                                    // raised the mean robust cost is undone and the lambda raised tenfold)
  double min_translation_step = 0.002;  // stop when a round moves less than both (mm, rad)
  double min_rotation_step = 2e-5;
  ContourMetricsOptions outline;    // how the outlines are rendered and measured
  // Weight of each silhouette-to-edge match relative to one contour point (0 = no edge term, the default; needs the
  // frame's image). The matches are the whole twin's silhouette (edges.structures, empty = every visible structure)
  // against the image edges, searched edges.search_px[round] px along the normals (the last range repeats) with the
  // snap's edge test and Huber scale. Measured on synthetic scenes with half-hidden contours: see docs/contours.md.
  double edge_weight = 0.0;
  ContourSnapOptions edges;
  bool Check() const {
    return rounds >= 1 && rim_px > 0 && huber_px > 0 && max_distance_px > 0 && damping >= 0 && outline.Check() &&
           edge_weight >= 0 && (edge_weight == 0 || edges.Check());
  }
};

struct ContourRegistrationResult {
  Rigid3 cam_from_twin;
  int rounds = 0;
  bool converged = false;
  int points = 0;              // rim points used in the last round
  double mean_px_before = 0;   // mean contour error (ContourAlignmentError, averaged over the contours) at the start
  double mean_px = 0;          // the same at the result
  // The edge term (zero when off): silhouette samples and those matched to an edge in the last round, and the RMS
  // distance (px, along the normals) of the matched ones to their edges at the result.
  int edge_sampled = 0;
  int edge_matched = 0;
  double edge_rms_px = 0;
};

// Registers from init. Fails on an unknown structure, an empty contour, or when no rim point lies near the observed
// contours at the start; with the edge term, also on a missing or wrong-sized image (8-bit grey or BGR, raw
// geometry) or when the silhouette is not in the image.
StatusOr<ContourRegistrationResult> RegisterToContours(const CameraModel& camera, const PatientTwin& twin,
                                                       const Rigid3& init_cam_from_twin,
                                                       const std::vector<StructureContour>& contours,
                                                       const ContourRegistrationOptions& options,
                                                       const cv::Mat& image);

// The same without an image (options.edge_weight must be 0).
StatusOr<ContourRegistrationResult> RegisterToContours(const CameraModel& camera, const PatientTwin& twin,
                                                       const Rigid3& init_cam_from_twin,
                                                       const std::vector<StructureContour>& contours,
                                                       const ContourRegistrationOptions& options = {});

}  // namespace twinlabel
