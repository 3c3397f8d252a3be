#pragma once
// Observed contours in the viewport: drawn over the image in their structure's colour, and the mouse and keys of
// contour drawing (click-to-add points, freehand drag, Enter or a click on the first point finishes, Backspace drops
// the last point, Esc cancels) and editing while Align > Contours shows (click selects, drag a vertex, Delete removes
// the vertex under the cursor, else the selected contour). Every change goes through Session's contour edits (one
// undoable, audited step each); the gesture state is session/contour_drawing.h.
#include <string>

#include "ui/app_state.h"

struct ImDrawList;
struct ImVec2;

namespace twinlabel::ui {

// Starts drawing a contour on the current frame (C, or Draw in Align > Contours) and shows the Contours tab; the
// structure is the last one picked, else the twin's first tumour, else its first structure.
void StartContourDrawing(AppState& app);
// Stores the drawn contour (Enter); a contour that cannot be stored stays being drawn and the reason is shown.
void FinishContourDrawing(AppState& app);
// Deletes the selected contour (one undo step).
void DeleteSelectedContour(AppState& app);
// The name of the structure new contours are of when none was picked: the first tumour, else the first structure.
std::string DefaultContourStructure(const PatientTwin& twin);

// The viewport's contour input for this frame; true when it took the mouse (the alignment gestures then do nothing).
// origin: the canvas's top-left corner (screen), hovered: the canvas is under the mouse.
bool HandleContourInput(AppState& app, const ImVec2& origin, bool hovered);
// The contour error of the current frame's contours at the working pose, computed once per frame, pose and
// contour edit (nullptr: no contours, twin or pose). While the pose is dragged the figures are those of the last
// pose before the drag and *stale is set.
const ContourErrorFigures* ContourErrorsAtWorkingPose(AppState& app, bool* stale);
// The same at the pose preview's pose (the cyan ghost), when a preview applies to the current frame.
const ContourErrorFigures* ContourErrorsAtPreview(AppState& app);
// Two lines (working pose, and the preview's when there is one): mean distance and Hausdorff in px and mm over the
// frame's contours; nothing when the frame has no contour. For the Pose tab and the Contours tab.
void DrawContourErrorSummary(AppState& app);

// Draws the current frame's contours, the one being drawn and the selection's vertices over the canvas.
void DrawContourOverlay(AppState& app, ImDrawList* draw_list, const ImVec2& origin);

}  // namespace twinlabel::ui
