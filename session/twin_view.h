#pragma once
// GL-free math that brings the twin into view: a fit that centres the twin's projected bounding box on the image
// centre and sizes it to a fraction of the image, anatomical view presets (from the prototype registration, else
// the twin's principal axes), and the mouse gestures' rotation speed, drag rotation and roll about a pivot.
// Camera frame OpenCV (x right, y down, z forward), pixels of the pinhole image of the camera, mm and radians.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"

namespace twinlabel {

// Vertices (twin frame, mm) of the visible structures, or of all structures when none is visible, thinned to at
// most max_points by a regular stride. Every structure counts, however far from the others.
std::vector<Eigen::Vector3d> TwinViewPoints(const PatientTwin& twin, size_t max_points = 20000);

// Axis-aligned box of projected points (pinhole pixels). Invalid when there are no points or one lies at or
// behind the camera centre.
struct ImageBox {
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();
  bool valid = false;
  Eigen::Vector2d Center() const { return 0.5 * (min + max); }
  Eigen::Vector2d Size() const { return max - min; }
};
ImageBox ProjectedBox(const std::vector<Eigen::Vector3d>& points_in_twin, const Rigid3& cam_from_twin,
                      const CameraModel& pinhole);

struct FitTwinOptions {
  // The projected box spans this fraction of the image along its limiting side (0.5: about half the image).
  double fill = 0.5;
  int max_iterations = 30;
  double tolerance = 0.005;  // stop when the fill is within this fraction and the centre within 0.5 px
  double min_depth_mm = 1.0; // every point stays at least this far in front of the camera
  bool Check() const { return fill > 0.01 && fill <= 1.0 && max_iterations > 0 && tolerance > 0 && min_depth_mm > 0; }
};

struct FitTwinResult {
  Rigid3 cam_from_twin;
  ImageBox box;            // the projected box at the result
  double achieved_fill = 0; // max(box width / image width, box height / image height)
  int iterations = 0;
};

// A pose with the given rotation that puts the centre of the twin's projected bounding box on the image centre
// and makes the box span options.fill of the image (the limiting side). Errors for a twin without vertices.
StatusOr<FitTwinResult> FitTwin(const PatientTwin& twin, const Eigen::Quaterniond& cam_from_twin_rotation,
                                const CameraModel& pinhole, const FitTwinOptions& options = {});
StatusOr<FitTwinResult> FitPoints(const std::vector<Eigen::Vector3d>& points_in_twin,
                                  const Eigen::Quaterniond& cam_from_twin_rotation, const CameraModel& pinhole,
                                  const FitTwinOptions& options = {});

enum class ViewPreset { kAnterior, kPosterior, kLateral, kMedial, kSuperior, kInferior };
constexpr int kNumViewPresets = 6;
// "anterior", "posterior", "lateral", "medial", "superior", "inferior".
const char* ViewPresetName(ViewPreset preset);

// Anatomical directions of the twin as unit vectors in the twin frame (right-handed: superior x lateral =
// -anterior, as in the prototype frame of assets/synth_kidney.h: superior +x, lateral +y, anterior -z).
struct TwinViewFrame {
  Eigen::Vector3d superior = Eigen::Vector3d::UnitX();
  Eigen::Vector3d lateral = Eigen::Vector3d::UnitY();
  Eigen::Vector3d anterior = -Eigen::Vector3d::UnitZ();
  // True when taken from the twin's prototype registration (prototype_from_twin); false for the principal-axes
  // fallback, where "superior" is the long axis, "lateral" the middle and "anterior" the shortest, signs arbitrary.
  bool anatomical = false;
  std::string source;  // one line for the UI saying where the directions come from
};

// The view frame of a twin: from prototype_from_twin when set, else the principal axes of the parenchyma (of all
// view points when the twin has no parenchyma). Errors when neither can be computed (too few or collinear points).
StatusOr<TwinViewFrame> ComputeTwinViewFrame(const PatientTwin& twin);

// cam_from_twin rotation of a preset: the camera looks at the named face (anterior: from the front, along
// -anterior) with superior up in the image; superior and inferior views have anterior up.
Eigen::Quaterniond PresetRotation(const TwinViewFrame& frame, ViewPreset preset);

// Degrees of rotation per pixel of drag such that dragging across the twin's screen diameter turns ~180 degrees;
// the diameter is clamped below by min_diameter_px so that a tiny or far twin does not spin wildly.
double RotationDegreesPerPixel(double screen_diameter_px, double min_diameter_px = 60.0);

// Rotation (camera frame) of a drag by delta_px: about the image-plane axis perpendicular to the drag, the front
// surface following the cursor, by |delta| * radians_per_px.
Eigen::Quaterniond DragRotation(const Eigen::Vector2d& delta_px, double radians_per_px);

// Signed angle (rad) swept by the cursor from from_px to to_px around center_px; positive is clockwise on screen
// (from +x towards +y in the image). Near the centre (within min_radius_px) the swept angle is unreliable and
// the horizontal motion times fallback_radians_per_px is used instead.
double RollAngle(const Eigen::Vector2d& center_px, const Eigen::Vector2d& from_px, const Eigen::Vector2d& to_px,
                 double fallback_radians_per_px, double min_radius_px = 8.0);

// Rotates the twin about the viewing ray through the pivot (twin frame) by angle_rad (positive: clockwise on
// screen); the pivot keeps its 3D position and its pixel.
Rigid3 RollAboutPivot(const Rigid3& cam_from_twin, double angle_rad, const Eigen::Vector3d& pivot_in_twin);

}  // namespace twinlabel
