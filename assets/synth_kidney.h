#pragma once
// Procedural kidney twins: a bean-shaped parenchyma (about 110 x 60 x 30 mm) with a hilum sinus on the medial
// border, an exophytic and an endophytic tumour, and renal artery, renal vein and ureter as capped tubes leaving
// the hilum. Twin frame: origin at the parenchyma's centroid, x along the long axis (superior +x), y lateral
// (+y lateral, hilum at -y), z anterior-posterior (anterior face at -z), mm.
#include <Eigen/Core>
#include <cstdint>

#include "core/twin.h"

namespace twinlabel {

struct SynthKidneyOptions {
  // Varies size, curvature, hilum, tumour sizes and positions and vessel paths ("several patients").
  uint32_t seed = 1;
  // Add the exophytic and the endophytic tumour.
  bool tumours = true;
  // Icosphere subdivisions of the parenchyma (5: 20480 faces).
  int parenchyma_subdivisions = 5;
  // Vertices per ring of the vessel and ureter tubes.
  int tube_sides = 16;
  bool Check() const;
};

// The parameters drawn for one kidney, in the final twin frame (mm).
struct SynthKidneyAnatomy {
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // ellipsoid semi-axes before bending and the hilum dent
  double bend_mm = 0;                                   // medial displacement of the poles
  double hilum_depth = 0;                               // radial dent of the hilum, fraction of the half width
  Eigen::Vector3d hilum_point = Eigen::Vector3d::Zero();  // centre of the hilum opening on the surface
  bool has_tumours = false;
  Eigen::Vector3d exophytic_centre = Eigen::Vector3d::Zero();
  double exophytic_radius = 0;
  Eigen::Vector3d endophytic_centre = Eigen::Vector3d::Zero();
  double endophytic_radius = 0;
};

struct SynthKidney {
  PatientTwin twin;
  SynthKidneyAnatomy anatomy;
};

// A kidney twin for a seed: structures "parenchyma", "tumour_exophytic", "tumour_endophytic" (role tumour),
// "artery", "vein", "ureter" (role urinary_tract); each mesh closed, outward-oriented, with vertex normals.
// prototype_from_twin is the identity (the twin frame is built aligned with the prototype's).
SynthKidney MakeSynthKidney(const SynthKidneyOptions& options = {});

// The mean shape of the generator (no random variation, no tumours): the shape prototype.
PatientTwin MakePrototypeKidney();

}  // namespace twinlabel
