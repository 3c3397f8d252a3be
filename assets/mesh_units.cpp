// Units guess from the bounding-box diagonal of an organ-sized mesh.
#include "assets/mesh_units.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace twinlabel {

UnitsCheck CheckUnits(const BoundingBox& box, const UnitsCheckOptions& options) {
  if (!options.Check()) throw std::invalid_argument("CheckUnits: invalid options");
  UnitsCheck check;
  check.diagonal = box.Diagonal();
  if (box.Empty() || check.diagonal <= 0.0 || !std::isfinite(check.diagonal)) {
    check.plausible_mm = false;
    check.message = "the mesh has no extent; cannot check its units";
    return check;
  }
  if (check.diagonal >= options.min_plausible_mm && check.diagonal <= options.max_plausible_mm) return check;
  struct Candidate {
    const char* unit;
    double scale;
  };
  const Candidate candidates[] = {{"m", 1000.0}, {"cm", 10.0}, {"um", 0.001}};
  double best_error = std::abs(std::log(check.diagonal / options.expected_diagonal_mm));
  for (const Candidate& c : candidates) {
    const double error = std::abs(std::log(check.diagonal * c.scale / options.expected_diagonal_mm));
    if (error < best_error) {
      best_error = error;
      check.suggested_unit = c.unit;
      check.suggested_scale = c.scale;
    }
  }
  check.plausible_mm = false;
  std::ostringstream msg;
  msg << "bounding-box diagonal is " << check.diagonal << " mm, implausible for an organ (expected about "
      << options.expected_diagonal_mm << " mm)";
  if (check.suggested_scale != 1.0)
    msg << "; the file looks like it is in " << check.suggested_unit << ": scale by " << check.suggested_scale;
  check.message = msg.str();
  return check;
}

}  // namespace twinlabel
