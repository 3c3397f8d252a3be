#pragma once
// `twinlabel twin init`: an editable *.twin.json guessed from mesh files or a folder of them (names, roles,
// colours and opacities, with scikit-surgery colours.txt / patient_defaults.json applied), and the list of guesses
// a person should check before labelling with it.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

struct TwinGuessOptions {
  // A structure whose centroid lies further than far_factor x the others' spread (median distance of their
  // centroids from their median centroid) from the others is doubtful, but never when it is under far_min_mm.
  double far_factor = 3.0;
  double far_min_mm = 30.0;
  // A mesh whose bounding-box diagonal is under this (file units) looks like it is in metres.
  double metres_diagonal = 1.0;
  bool Check() const { return far_factor > 0 && far_min_mm >= 0 && metres_diagonal > 0; }
};

struct TwinGuess {
  PatientTwin twin;                   // meshes as read; `file` as written to the description
  nlohmann::json description;         // the twin.json document
  std::vector<std::string> warnings;  // every doubtful guess, in words a user can act on
  bool outside_paths = false;         // some file is not below the description's folder (written absolute)
};

// Reads `inputs` (one folder, or mesh files; a colours.txt / patient_defaults.json among the files or beside the
// meshes is applied) and guesses a twin description to be written at `out_path`. Structure files are written
// relative to out_path's folder when they lie below it, absolute otherwise. Checks: two meshes claiming the
// parenchyma (the far one, when there is one, becomes "other" and hidden), a mesh far from the others (mm), a mesh
// or twin that looks like metres (the twin's "units" is then guessed as "m").
StatusOr<TwinGuess> GuessTwin(const std::vector<std::string>& inputs, const std::string& out_path,
                              const TwinGuessOptions& options = {});

// The doubtful guesses of a twin read from meshes (see GuessTwin): units, far meshes, two parenchyma claimants.
// With `fix`, a far parenchyma claimant becomes "other" and hidden. `units` gets the twin's guessed unit.
std::vector<std::string> ReviewTwinGuesses(PatientTwin* twin, bool fix, std::string* units,
                                           const TwinGuessOptions& options = {});

// Writes guess.description to `out_path` (atomically: a temporary file renamed over it).
Status WriteTwinGuess(const std::string& out_path, const TwinGuess& guess);

}  // namespace twinlabel
