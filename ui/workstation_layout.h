#pragma once
// One frame of the workstation's interface into the current ImGui frame: the menu bar, the side panel (sections
// with tabs), the viewport, the bottom pane (timeline, film strip / plots), the status bar and the floating
// windows (help, guide, about, legend, go to frame). Measures what it drew into app.layout_report. Used by
// RunWorkstation and by the layout tests (which run it without a window, on an offscreen GL context).
#include "ui/app_state.h"

namespace twinlabel::ui {

void DrawWorkstationFrame(AppState& app);

// Helpers for the layout code (layout.cpp), to be called inside an ImGui frame:
// BeginTabItem that records the label's needed width and the tab's width in app.layout_report (select: make it the
// selected tab this frame).
bool LayoutTabItem(AppState& app, const char* label, bool select);
// The last item's and the current window's screen rectangles.
LayoutRect LastItemRect();
LayoutRect CurrentWindowRect();
// The narrowest side panel in which every tab label of every section fits (screen pixels, current font and style).
float MinSidePanelWidth();

}  // namespace twinlabel::ui
