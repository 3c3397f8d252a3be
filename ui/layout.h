#pragma once
// The workstation's layout: the side panel's sections (Align, Twin, Review, Project, three of them with their own
// tabs), the bottom pane's tabs (film strip, pose plots), the splitter positions, and what the last drawn frame
// measured (tab widths against their labels, the status bar's rectangle), so that tests and the app can check that
// nothing is clipped. No ImGui types here: the measuring lives in layout.cpp, the settings file in
// layout_settings.cpp.
#include <string>
#include <vector>

namespace twinlabel::ui {

// The side panel's top-level sections, in tab order.
enum class PanelGroup { kAlign = 0, kTwin = 1, kReview = 2, kProject = 3 };
inline constexpr int kNumPanelGroups = 4;
// The Align section's tabs and the Project section's tabs, in tab order.
enum class AlignTab { kPose = 0, kLandmarks = 1, kRegister = 2, kLearned = 3, kContours = 4 };
inline constexpr int kNumAlignTabs = 5;
enum class ProjectTab { kSequences = 0, kJobs = 1, kHistory = 2 };
inline constexpr int kNumProjectTabs = 3;
// The Review section's tabs: anomaly flags, keyframe proposals.
enum class ReviewTab { kFlags = 0, kProposals = 1 };
inline constexpr int kNumReviewTabs = 2;
// The bottom pane's tabs under the timeline.
enum class BottomTab { kFilmStrip = 0, kPlots = 1 };

// Tab labels, indexed by the enums above.
const char* PanelGroupLabel(PanelGroup group);
const char* AlignTabLabel(AlignTab tab);
const char* ProjectTabLabel(ProjectTab tab);
const char* ReviewTabLabel(ReviewTab tab);

// What the user arranged; kept between runs (layout_settings.h). Sizes in screen pixels.
struct LayoutState {
  float left_width = 340.0f;     // side panel
  float bottom_height = 215.0f;  // timeline, film strip / plots
  PanelGroup group = PanelGroup::kAlign;
  AlignTab align_tab = AlignTab::kPose;
  ProjectTab project_tab = ProjectTab::kSequences;
  ReviewTab review_tab = ReviewTab::kFlags;
  BottomTab bottom_tab = BottomTab::kFilmStrip;
  bool show_film_strip = true;
  bool show_plots = true;
  // For this many more frames the tabs above are selected programmatically (after loading the settings, or when
  // code picks a section); ImGui shows a newly selected tab's contents one frame later, a sub-tab one more.
  int select_frames = 3;
  void Select() { select_frames = 3; }
};

// A screen rectangle (pixels, top-left origin).
struct LayoutRect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float width() const { return x1 - x0; }
  float height() const { return y1 - y0; }
  bool Contains(const LayoutRect& r, float tol = 0.5f) const {
    return r.x0 >= x0 - tol && r.y0 >= y0 - tol && r.x1 <= x1 + tol && r.y1 <= y1 + tol;
  }
  bool Overlaps(const LayoutRect& r) const { return r.x0 < x1 && x0 < r.x1 && r.y0 < y1 && y0 < r.y1; }
};

// Measured while drawing one frame; cleared at its start.
struct LayoutReport {
  struct Tab {
    std::string label;
    float label_width = 0;  // what the label needs, frame padding included
    float tab_width = 0;    // what the tab got
    bool Clipped() const { return tab_width + 0.5f < label_width; }
  };
  std::vector<Tab> tabs;
  LayoutRect window;       // the main viewport
  LayoutRect status_bar;   // the status bar's child window
  LayoutRect status_text;  // the text drawn in it (its first line)
  LayoutRect canvas;       // the image canvas of the viewport
  LayoutRect image;        // the frame's image on the canvas (may extend past it when zoomed)
  LayoutRect preview_bar;  // the proposal bar (empty when none is shown)
  LayoutRect bottom_pane;  // the pane under the timeline splitter
  LayoutRect film_strip;   // the film strip's thumbnails (empty when not drawn)
  int timeline_draw_calls = 0;  // shapes the timeline and its minimap drew (bounded by their width, not the frames)
};

}  // namespace twinlabel::ui
