#pragma once
// The one definition of a pose's error against a label, used by `twinlabel register learned`, `twinlabel evaluate`,
// `twinlabel train`, the workstation's Learned tab and mirrored by tools/train/pose_errors.py (docs/metrics.md):
// translation error at the twin's centroid (mm), rotation error as the geodesic angle (deg) and vertex error as the
// mean distance over every vertex of the twin's reference structure (mm). Both poses are cam_from_twin (or both
// cam_from_prototype with the reference points in the prototype frame: the figures are the same).
#include <Eigen/Core>
#include <vector>

#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

// The points the errors are measured on, in the twin's frame (mm): every vertex of the parenchyma (the first
// structure when there is none) and the twin's centroid (PatientTwin::Centroid: the parenchyma's volume centroid).
struct PoseErrorReference {
  std::vector<Eigen::Vector3d> vertices;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};
PoseErrorReference MakePoseErrorReference(const PatientTwin& twin);

// Distance of a predicted pose to a label.
struct PoseError {
  double translation_mm = 0;         // |pred * centroid - label * centroid|
  double rotation_deg = 0;           // angle of R_pred * R_label^T, in [0, 180]
  double vertex_mm = 0;              // mean |pred * v - label * v| over the reference vertices
  double origin_translation_mm = 0;  // |t_pred - t_label|: the error at the mesh file's origin (an extra figure;
                                     // far from the organ for scanner-coordinate meshes)
};
PoseError ComparePoses(const PoseErrorReference& reference, const Rigid3& predicted, const Rigid3& label);
// The same with the reference made from `twin` (MakePoseErrorReference) for one comparison.
PoseError ComparePoses(const PatientTwin& twin, const Rigid3& predicted, const Rigid3& label);

// Mean distance (mm) of every `step`-th vertex of the twin's reference structure under two poses; step 1 is the
// vertex error of ComparePoses.
double MeanVertexDistanceMm(const PatientTwin& twin, const Rigid3& a, const Rigid3& b, size_t step = 1);

}  // namespace twinlabel
