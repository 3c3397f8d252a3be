#include "session/contour_error_view.h"

#include <chrono>

namespace twinlabel {

ContourErrorFigures ComputeContourErrors(const CameraModel& camera, const PatientTwin& twin,
                                         const Rigid3& cam_from_twin, const std::vector<ObservedContour>& contours,
                                         const ContourMetricsOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  ContourErrorFigures out;
  for (const ObservedContour& c : contours) {
    ContourErrorRow row;
    row.contour_id = c.id;
    row.structure = c.structure;
    auto e = ContourAlignmentError(camera, twin, c.structure, cam_from_twin, c.points_px, c.closed, options);
    if (e.ok()) {
      row.measured = true;
      row.error = *e;
      ++out.measured;
      out.mean_px += e->mean_px;
      out.hausdorff_px += e->hausdorff_px;
      out.mean_mm += e->mean_mm;
      out.hausdorff_mm += e->hausdorff_mm;
    } else {
      row.problem = e.status().message();
    }
    out.rows.push_back(std::move(row));
  }
  if (out.measured > 0) {
    out.mean_px /= out.measured;
    out.hausdorff_px /= out.measured;
    out.mean_mm /= out.measured;
    out.hausdorff_mm /= out.measured;
  }
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

const ContourErrorFigures& ContourErrorCache::Get(const CameraModel& camera, const PatientTwin& twin,
                                                  uint64_t twin_key, int64_t sequence_id, int64_t frame,
                                                  const Rigid3& cam_from_twin, uint64_t revision,
                                                  const std::vector<ObservedContour>& contours) {
  const bool same = valid_ && twin_key == twin_key_ && sequence_id == sequence_id_ && frame == frame_ &&
                    revision == revision_ && width_ == camera.width && height_ == camera.height &&
                    cam_from_twin.ToMatrix4() == pose_.ToMatrix4();
  if (same) return figures_;
  figures_ = ComputeContourErrors(camera, twin, cam_from_twin, contours);
  ++computations_;
  valid_ = true;
  twin_key_ = twin_key;
  sequence_id_ = sequence_id;
  frame_ = frame;
  revision_ = revision;
  width_ = camera.width;
  height_ = camera.height;
  pose_ = cam_from_twin;
  return figures_;
}

}  // namespace twinlabel
