#pragma once
// Does a calibration fit a video? Same size, a pure resize (the camera can be scaled), an anisotropic resize
// (e.g. one interlaced field, 1920x540 against 1920x1080), or another resolution altogether.
#include <string>

#include "core/camera_model.h"
#include "core/status.h"

namespace twinlabel {

struct CalibrationSizeCheck {
  bool same_size = false;
  bool pure_resize = false;        // both axes scaled by the same factor (within 0.5 px)
  bool anisotropic_resize = false;  // both axes scaled, by different integer-ish factors (fields, squeezed video)
  double scale_x = 1.0;            // video size / calibration size
  double scale_y = 1.0;
  std::string message;             // empty when the sizes match
};

// Compares the calibration's image size with a video's (pixels).
CalibrationSizeCheck CompareCalibrationSize(const CameraModel& camera, int video_width, int video_height);

// Ok when the sizes match; otherwise an error a user can act on, naming both sizes and the scale factor.
Status CheckCalibrationSize(const CameraModel& camera, int video_width, int video_height);

// The camera for a video of another size: itself when the sizes match, the scaled camera for a pure resize when
// allow_resize, and an error otherwise.
StatusOr<CameraModel> CameraForVideo(const CameraModel& camera, int video_width, int video_height,
                                     bool allow_resize = true);

}  // namespace twinlabel
