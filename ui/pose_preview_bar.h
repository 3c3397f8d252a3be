#pragma once
// The pose preview (session/pose_preview.h) in the viewport: its ghost contour over the frame and the bar under the
// image with the preview's figures and its actions (Accept as keyframe, Use as start, Discard).
#include "core/camera_model.h"
#include "session/pose_preview.h"

struct ImDrawList;
struct ImVec2;

namespace twinlabel::ui {

struct AppState;
// The TwinRenderer slot the ghost is rendered into (the viewport uses 0, the film strip 1..).
inline constexpr int kPosePreviewSlot = 64;
// Renders (when changed) and draws the ghost contour over the image rectangle p0-p1 of the viewport; nothing when
// no preview applies to the current frame. pinhole: the camera without distortion (the overlay's camera).
void DrawPosePreviewGhost(AppState& app, ImDrawList* draw_list, const ImVec2& p0, const ImVec2& p1,
                          const CameraModel& pinhole);
// The height (screen pixels) of the bar DrawPosePreviewBar draws; 0 when no preview is active.
float PosePreviewBarHeight(const AppState& app);
// The bar with the preview's owner, doubt, figures, distance to the working pose and the three actions, at the
// cursor (under the viewport's canvas, which leaves it PosePreviewBarHeight). Nothing when no preview is active.
void DrawPosePreviewBar(AppState& app);

}  // namespace twinlabel::ui
