#pragma once
// GL-free math of manual alignment: arcball rotation about the twin centroid, image-plane translation that keeps
// a grabbed surface point under the cursor, motion along the viewing ray, nudges, Euler fields and ray picking.
// Camera frame OpenCV (x right, y down, z forward), pixels of the pinhole image of K, mm and radians.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/twin.h"

namespace twinlabel {

// Speed factor of a gesture: Shift = fine (0.1), Ctrl = coarse (10), both or none = 1.
double ModifierScale(bool shift, bool ctrl);

// Point on the arcball sphere (unit vector, camera frame) under a pixel; the sphere is centred on center_px with
// radius_px and bulges towards the camera (negative z). Outside the disc the point lies on the rim.
Eigen::Vector3d ArcballVector(const Eigen::Vector2d& pixel, const Eigen::Vector2d& center_px, double radius_px);

// Rotation (camera frame) that carries the arcball point under from_px onto the one under to_px, with its angle
// multiplied by scale (modifier speed).
Eigen::Quaterniond ArcballRotation(const Eigen::Vector2d& from_px, const Eigen::Vector2d& to_px,
                                   const Eigen::Vector2d& center_px, double radius_px, double scale = 1.0);

// Applies a rotation given in the camera frame about a pivot given in the twin frame (the pivot stays put).
Rigid3 RotateAboutPivot(const Rigid3& cam_from_twin, const Eigen::Quaterniond& rotation_in_cam,
                        const Eigen::Vector3d& pivot_in_twin);

// Translates in the camera so that the twin point `grabbed_in_twin` (at its current depth) projects onto
// target_px in the pinhole image. With scale != 1 the motion is scaled (fine/coarse).
Rigid3 TranslateInImagePlane(const Rigid3& cam_from_twin, const CameraModel& camera,
                             const Eigen::Vector3d& grabbed_in_twin, const Eigen::Vector2d& target_px,
                             double scale = 1.0);

// Moves the twin along the camera ray through `point_in_twin` by distance_mm (positive = away from the camera);
// the point keeps its pixel. Depth never goes below min_depth_mm.
Rigid3 MoveAlongRay(const Rigid3& cam_from_twin, const Eigen::Vector3d& point_in_twin, double distance_mm,
                    double min_depth_mm = 1.0);

// Keyboard nudges in the camera frame: translation (mm) and rotation about a camera axis (rad) about a pivot.
Rigid3 NudgeTranslation(const Rigid3& cam_from_twin, const Eigen::Vector3d& delta_in_cam_mm);
Rigid3 NudgeRotation(const Rigid3& cam_from_twin, const Eigen::Vector3d& axis_in_cam, double angle_rad,
                     const Eigen::Vector3d& pivot_in_twin);

// Euler angles (degrees) of the numeric fields: R = Rz(c) * Ry(b) * Rx(a), returned as (a, b, c).
Eigen::Vector3d EulerDegreesFromRotation(const Eigen::Quaterniond& rotation);
Eigen::Quaterniond RotationFromEulerDegrees(const Eigen::Vector3d& abc_deg);

// A surface point of the twin hit by a camera ray.
struct TwinHit {
  int structure = -1;
  int face = -1;
  double distance_mm = 0;          // along the unit ray from the camera centre
  Eigen::Vector3d point_in_twin;   // mm, twin frame
  Eigen::Vector3d point_in_cam;    // mm, camera frame
};

// Nearest visible-structure triangle hit by the ray through a pinhole pixel (both faces count), or nullopt.
std::optional<TwinHit> PickTwin(const PatientTwin& twin, const Rigid3& cam_from_twin, const CameraModel& camera,
                                const Eigen::Vector2d& pixel);

// A pose that shows the whole twin centred in the image, keeping the current rotation: the projected bounding box
// of all (visible) structures is centred on the image centre and spans `fill` (0-1) of the image along its
// limiting side (FitTwin of session/twin_view.h; the pose is returned unchanged for a twin without vertices).
Rigid3 FitView(const PatientTwin& twin, const Rigid3& cam_from_twin, const CameraModel& camera, double fill = 0.6);

}  // namespace twinlabel
