#pragma once
// The single conversion of an OpenCV camera to OpenGL. GL-free math so that it can be tested without a context.
#include <Eigen/Core>

#include "core/camera_model.h"
#include "core/rigid3.h"

namespace twinlabel::ui {

// Maps points in the OpenCV camera frame (mm) to OpenGL clip coordinates for a viewport of camera.width x
// camera.height pixels, such that GL framebuffer row v holds image row v (row 0 = top of the image, which is how
// glReadPixels and texture uploads order rows) and pixel centres agree with CameraModel::ProjectPinhole.
// Depth maps near_mm -> -1 and far_mm -> +1. Distortion is ignored (the pinhole image of K).
Eigen::Matrix4d GlClipFromCam(const CameraModel& camera, double near_mm, double far_mm);

// GlClipFromCam(camera) * cam_from_twin as a 4x4 (column-major float, ready for glUniformMatrix4fv).
Eigen::Matrix4f GlClipFromTwin(const CameraModel& camera, const Rigid3& cam_from_twin, double near_mm,
                               double far_mm);

// The pixel (OpenCV convention) that a clip-space point lands on: the inverse of the viewport transform.
Eigen::Vector2d PixelFromClip(const CameraModel& camera, const Eigen::Vector4d& clip);

}  // namespace twinlabel::ui
