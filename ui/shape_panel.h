#pragma once
// The twin against the shape prototype (issue 9 in the workstation): a section of the Twin tab runs the
// registration of the twin's parenchyma to the prototype off the UI thread and shows its figures; a floating
// "Shape residual" window shows the twin coloured by its distance to the prototype (blue 0 to red at the colour
// scale's top), turned by dragging, with a colour bar; the coloured twin can be written as a PLY (shape_panel.cpp).
#include "ui/app_state.h"

namespace twinlabel::ui {

// Inside the Twin tab.
void DrawShapeSection(AppState& app);
// The 3D window; drawn each frame by the workstation while it is open.
void DrawShapeWindow(AppState& app);

}  // namespace twinlabel::ui
