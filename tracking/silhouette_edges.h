#pragma once
// Silhouette-to-edge matching, the measurement shared by the contour snap (tracking/contour_snap.h) and the edge
// term of contour-guided registration (tracking/contour_registration.h): the twin's silhouette is rendered at a
// pose, its outer contour sampled and lifted to twin points, and each sample searched along its outward normal for
// the strongest step edge of the rim's dominant polarity where the image gradient's direction matches the normal.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/contour_snap.h"
#include "tracking/twin_view.h"

namespace twinlabel {

// One camera of a silhouette-to-edge fit: its edge images and its pose relative to the reference (left) camera.
struct SilhouetteEdgeView {
  CameraModel camera;    // the raw (distorted) camera of the image
  Rigid3 view_from_ref;  // identity for a mono fit
  cv::Mat grey, gx, gy;  // CV_32F, smoothed (ContourSnapOptions::gradient_sigma_px), Sobel / 8
  std::unique_ptr<TwinView> twin_view;
  cv::Mat mask, soft, blurred, mask_gx, mask_gy;  // the contour sampling's images, reused from round to round
};

// Prepares one view from an 8-bit grey or BGR image of the camera's size; `which` names it in error messages.
// Uses the edge-search fields of `options` (gradient_sigma_px, structures).
Status PrepareSilhouetteEdgeView(const cv::Mat& image, const CameraModel& camera, const Rigid3& view_from_ref,
                                 const PatientTwin& twin, const ContourSnapOptions& options, const char* which,
                                 SilhouetteEdgeView* view);

// A match: a twin point, the view it was seen in, the raw edge pixel it should project onto and the unit outward
// normal there (raw pixels).
struct SilhouetteEdgeMatch {
  size_t view;
  Eigen::Vector3d p_in_twin;
  Eigen::Vector2d normal, target;
};

// The silhouette of the twin at `pose` (reference camera from twin) in every view, sampled (options.samples a view)
// and matched to image edges within `range` px along the normals. Returns the samples taken (all views).
int FindSilhouetteEdgeMatches(std::vector<SilhouetteEdgeView>& views, const Rigid3& pose, double range,
                              const ContourSnapOptions& options, std::vector<SilhouetteEdgeMatch>* matches);

// The Huber loss of a residual e with scale k (0.5 e^2 inside k).
double EdgeHuber(double e, double k);

// The signed distance (px) along the match's normal from its target to the projection of its point at `pose`, and
// its Jacobian for a left perturbation (translation, rotation) of the reference pose (pinhole part of the camera).
// False when the point is behind the camera or does not project.
bool SilhouetteEdgeResidual(const SilhouetteEdgeView& view, const Rigid3& pose, const SilhouetteEdgeMatch& match,
                            double* residual, Eigen::Matrix<double, 1, 6>* jacobian);

// How badly the silhouette at `pose` misses the image edges: the mean robust cost over all contour samples of the
// edge distance within `range` px, a sample without an edge there costing as much as one at the range's end.
// Lower is better (px-like units); infinity when the silhouette is not in view.
double SilhouetteEdgeMisfit(std::vector<SilhouetteEdgeView>& views, const Rigid3& pose, double range,
                            const ContourSnapOptions& options);

// The same for one image and camera (prepares the view): for diagnosis, e.g. the misfit at a result against the
// misfit at the ground truth.
StatusOr<double> SilhouetteEdgeMisfitAt(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                        const Rigid3& cam_from_twin, double range,
                                        const ContourSnapOptions& options = {});

}  // namespace twinlabel
