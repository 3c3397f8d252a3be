#pragma once
// Contour snap: refines cam_from_twin so that the twin's projected silhouette lies on image edges. Each round
// renders the silhouette at the current pose, samples its outer contour (lifted to twin points), searches along the
// contour normals for the strongest step edge (of the rim's dominant polarity) where the image gradient's direction
// matches the normal, then runs damped
// Gauss-Newton (Levenberg-Marquardt) on the 6-DoF pose over the point-to-edge distances along the normals.
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "assets/calibration_io.h"
#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

struct ContourSnapOptions {
  int samples = 200;                 // contour points per round
  // Search half-lengths along the normals (px), one round each (coarse to fine); more rounds repeat the last.
  std::vector<double> search_px = {24, 16, 10, 6, 4, 4};
  double gradient_sigma_px = 0.8;    // Gaussian smoothing of the image before the edge search
  // Edges are scored by their step contrast: mean grey inside minus outside over this many px each side.
  int contrast_window_px = 2;
  double min_gradient = 6.0;         // minimum step contrast (grey levels); weaker edges are not matched
  // The contour samples are the silhouette mask's outermost pixels, whose centres lie inside the silhouette's
  // boundary: on average about half a pixel (measured on synthetic scenes at the true pose: the matched edges lie
  // 0.6-0.67 px outward of the samples). The edge distance is measured from the boundary, this far outward of the
  // sample along its normal (px; 0 = from the sample itself, which pulls the silhouette that much too wide, i.e.
  // the twin too near in depth: 1-1.5 mm at 320x256).
  double rim_offset_px = 0.6;
  double min_direction_cos = 0.7;    // |cos| between the image gradient and the contour normal
  double huber_px = 2.0;             // robust loss scale
  // Matches farther than this from their edge (px) get no weight in the Gauss-Newton steps (0 = none dropped):
  // a wrong edge then stops pulling instead of pulling with the Huber loss's constant force.
  double truncate_px = 0.0;
  int gauss_newton_iterations = 8;   // per round, with the matches of that round
  double damping = 1e-3;             // Levenberg-Marquardt lambda relative to the diagonal
  // Convergence: the fit has stopped improving when, over the last converged_rounds rounds (all at the last
  // search range, fresh matches each), the pose moved the matched contour points along their normals by less than
  // min_step_px net (RMS; a slide along the contour or a step the edges cannot see is no improvement, and the
  // matches' own jitter moves the pose a few tenths of a pixel back and forth) and each round lowered the robust
  // edge cost by less than min_relative_improvement of its start on average. The snap then stops; otherwise it repeats the last
  // range up to extra_rounds more times and reports not converged when it was still improving at that cap.
  // Measured on synthetic 640x512 scenes from 3-5 mm / 3-5 deg off: at the snap's floor the net normal motion over
  // two rounds is 0.1-0.65 px and the improvement 0-7 % a round; a snap still descending moves 4.5-7 px and gains
  // 28-59 %.
  double min_step_px = 1.0;
  double min_relative_improvement = 0.1;
  int converged_rounds = 2;
  int extra_rounds = 4;
  std::vector<int> structures;       // structures whose silhouette is used; empty = all visible
  // For each value, also snap with the rotation held in the rounds searching wider than it (px; 0 = in every round,
  // a translation-only snap): wide searches take wrong edges, and a rotation fitted to them can end in another basin
  // where the silhouette fits almost as well (a nearly symmetric organ). Of the snaps whose edge misfit is within
  // misfit_tolerance (relative) of the best, the one that turned least from the start is kept. Empty = one snap.
  std::vector<double> translation_first_px = {10, 6, 0};
  double misfit_tolerance = 0.1;
  // Prior on the rotation in the translation-first snaps: a turn from the start of this many degrees costs as much
  // as half a pixel squared per matched point (0 = none). Along directions the edges fix it barely moves the answer;
  // along a direction they barely fix (a near-symmetric organ's silhouette) it keeps the start.
  double rotation_prior_deg = 5.0;
  bool Check() const {
    return samples >= 12 && contrast_window_px >= 1 && std::abs(rim_offset_px) <= 2 && !search_px.empty() &&
           gradient_sigma_px >= 0 && min_gradient >= 0 && min_direction_cos >= 0 && min_direction_cos < 1 &&
           huber_px > 0 && truncate_px >= 0 && gauss_newton_iterations >= 1 &&
           damping >= 0 && misfit_tolerance >= 0 && rotation_prior_deg >= 0 && min_step_px >= 0 &&
           min_relative_improvement >= 0 && converged_rounds >= 1 && extra_rounds >= 0;
  }
};

struct ContourSnapResult {
  Rigid3 cam_from_twin;
  int rounds = 0;
  int matched = 0;         // contour samples matched to an edge in the last round (all views)
  int sampled = 0;         // contour samples in the last round (all views)
  double rms_before_px = 0;  // RMS distance along the normals to the matched edges, first round, before moving
  double rms_px = 0;       // the same after the last round
  // True when the fit stopped improving (see ContourSnapOptions). The figures below are those it was judged by,
  // over the last min(converged_rounds, rounds) rounds.
  bool converged = false;
  double last_step_px = 0;               // net RMS motion of the matched contour points along their normals (px)
  double last_step_mm = 0;               // net pose step (translation, mm)
  double last_step_deg = 0;              // and its rotation (deg)
  double last_relative_improvement = 0;  // mean per round of (cost before - after) / cost before, robust edge cost
  int window_rounds = 0;                 // how many of those rounds searched the final range
  // Mean robust edge cost per contour sample at the last search range (px-like units; unmatched samples count as
  // at the range's end), by which candidate snaps were compared; 0 when only one snap ran.
  double edge_misfit = 0;
  // How well the edges fix the rotation: the standard deviation (deg) of the rotation along its least constrained
  // axis (camera frame, unit), from the Gauss-Newton normal matrix of the last round with the translation
  // marginalised and the residuals' own scale. A nearly symmetric organ's silhouette leaves the rotation about the
  // view axis weak.
  double weakest_rotation_sigma_deg = 0;
  Eigen::Vector3d weakest_rotation_axis = Eigen::Vector3d::Zero();
};

// Snaps the twin to the edges of `image` (8-bit grey or BGR, the camera's size, raw geometry) from init.
// Fails on bad input, when the twin is not in view, or when too few contour points find an edge.
StatusOr<ContourSnapResult> SnapContour(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                        const Rigid3& init_cam_from_twin, const ContourSnapOptions& options = {});

struct SilhouetteEdgeView;  // tracking/silhouette_edges.h

// The same in views already prepared by PrepareSilhouetteEdgeView (tracking/silhouette_edges.h) with the same
// gradient_sigma_px and structures as `options`; the pose is that of the views' reference camera. For a caller that
// snaps one image many times (the proposal chain), which then blurs it, takes its gradients and sets up its
// rendering once instead of per snap. The result is the same as SnapContour's.
StatusOr<ContourSnapResult> SnapContourInViews(std::vector<SilhouetteEdgeView>& views,
                                               const Rigid3& init_ref_from_twin, const ContourSnapOptions& options = {});

// The same over both views of a stereo pair (raw images of the calibration's cameras): every contour point of each
// view adds its edge distance, and the pose (left camera, cam_from_twin) is solved over all of them.
StatusOr<ContourSnapResult> SnapContourStereo(const cv::Mat& left, const cv::Mat& right,
                                              const Calibration& calibration, const PatientTwin& twin,
                                              const Rigid3& init_cam_from_twin, const ContourSnapOptions& options = {});

}  // namespace twinlabel
