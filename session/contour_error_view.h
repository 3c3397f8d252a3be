#pragma once
// The contour alignment error shown next to the pose figures: each observed contour of a frame against the outline
// of its structure projected at a pose (tracking/contour_metrics.h, the code `twinlabel evaluate` runs), kept per
// frame and pose so that it is computed once when the pose or the contours change, not at every drawn frame.
// ImGui-free (tested).
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"
#include "labelling/observed_contour.h"
#include "tracking/contour_metrics.h"

namespace twinlabel {

// One contour's figures, or why it could not be measured (structure out of view, unknown name).
struct ContourErrorRow {
  int64_t contour_id = 0;
  std::string structure;
  bool measured = false;
  ContourError error;
  std::string problem;
};

// Every contour of a frame at one pose, with the means over the measured ones.
struct ContourErrorFigures {
  std::vector<ContourErrorRow> rows;
  int measured = 0;
  double mean_px = 0, hausdorff_px = 0;  // mean over the measured contours of their mean distance / Hausdorff
  double mean_mm = 0, hausdorff_mm = 0;
  double ms = 0;                         // time the computation took
};

// Measures each contour at cam_from_twin (ContourAlignmentError with `options`); never fails as a whole.
ContourErrorFigures ComputeContourErrors(const CameraModel& camera, const PatientTwin& twin,
                                         const Rigid3& cam_from_twin, const std::vector<ObservedContour>& contours,
                                         const ContourMetricsOptions& options = {});

// The figures of the last (frame, pose, contours) asked for; recomputed only when one of them changes.
class ContourErrorCache {
 public:
  // `revision` names the contours' version (Session::contours_revision()), `twin_key` the twin (a relinked twin
  // differs). Returns the figures for these inputs, computing them when they differ from the last call.
  const ContourErrorFigures& Get(const CameraModel& camera, const PatientTwin& twin, uint64_t twin_key,
                                 int64_t sequence_id, int64_t frame, const Rigid3& cam_from_twin, uint64_t revision,
                                 const std::vector<ObservedContour>& contours);
  // The last figures (empty before the first Get) and how often Get computed.
  const ContourErrorFigures& last() const { return figures_; }
  int computations() const { return computations_; }

 private:
  bool valid_ = false;
  uint64_t twin_key_ = 0, revision_ = 0;
  int64_t sequence_id_ = 0, frame_ = -1;
  Rigid3 pose_;
  int width_ = 0, height_ = 0;
  ContourErrorFigures figures_;
  int computations_ = 0;
};

}  // namespace twinlabel
