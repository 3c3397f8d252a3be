#pragma once
// Units sanity check for organ-sized meshes: a kidney is about 110 mm across its bounding-box diagonal, so a
// diagonal near 0.11 suggests metres and near 11 suggests centimetres.
#include <string>

#include "core/mesh.h"

namespace twinlabel {

struct UnitsCheckOptions {
  // Typical bounding-box diagonal of the whole twin (mm); kidney ~110 mm.
  double expected_diagonal_mm = 110.0;
  // Diagonals in [min_plausible_mm, max_plausible_mm] are taken as millimetres without a warning.
  double min_plausible_mm = 20.0;
  double max_plausible_mm = 1000.0;
  bool Check() const {
    return expected_diagonal_mm > 0 && min_plausible_mm > 0 && max_plausible_mm > min_plausible_mm;
  }
};

// The verdict: `suggested_scale` multiplies coordinates to reach mm (1, 10 for cm, 1000 for m, 0.001 for um).
struct UnitsCheck {
  double diagonal = 0.0;        // bounding-box diagonal in file units
  bool plausible_mm = true;     // no warning
  double suggested_scale = 1.0;
  std::string suggested_unit = "mm";  // the unit the file seems to be in: "mm", "cm", "m" or "um"
  std::string message;          // empty when plausible, else a warning a user can act on
};

// Looks at the bounding box (file units) and suggests the scale to millimetres.
UnitsCheck CheckUnits(const BoundingBox& box, const UnitsCheckOptions& options = {});

}  // namespace twinlabel
