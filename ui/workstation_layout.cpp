// The workstation's frame: menu bar, then a host window split into the side panel (sections Align, Twin, Review,
// Project), the viewport, the bottom pane (timeline with the film strip / pose plots) and the status bar.
#include "ui/workstation_layout.h"

#include <imgui.h>

#include <algorithm>

#include "ui/navigation_actions.h"
#include "ui/panels.h"
#include "ui/recent_projects.h"
#include "ui/shape_panel.h"
#include "ui/twin_view_actions.h"

namespace twinlabel::ui {
namespace {

// A draggable bar between two panes; returns the drag delta along its axis (screen pixels).
float Splitter(const char* id, bool vertical, float thickness, float length) {
  const ImVec2 size = vertical ? ImVec2(thickness, length) : ImVec2(length, thickness);
  ImGui::InvisibleButton(id, size);
  const bool active = ImGui::IsItemActive();
  if (ImGui::IsItemHovered() || active)
    ImGui::SetMouseCursor(vertical ? ImGuiMouseCursor_ResizeEW : ImGuiMouseCursor_ResizeNS);
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  ImGui::GetWindowDrawList()->AddRectFilled(a, b, ImGui::GetColorU32(active ? ImGuiCol_SeparatorActive
                                                                           : ImGuiCol_Separator));
  if (!active) return 0.0f;
  return vertical ? ImGui::GetIO().MouseDelta.x : ImGui::GetIO().MouseDelta.y;
}

void NavigationItem(AppState& app, const char* label, const char* keys, NavTarget target, bool forward) {
  if (ImGui::MenuItem(label, keys, false, app.session != nullptr)) Navigate(app, target, forward);
}

void DrawMenuBar(AppState& app) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open / new project...", "Ctrl+O")) app.show_project_browser = true;
    if (ImGui::BeginMenu("Recent")) {
      for (const std::string& path : LoadRecentProjects())
        if (ImGui::MenuItem(path.c_str())) OpenProject(app, path);
      ImGui::EndMenu();
    }
    if (ImGui::MenuItem("Save", "Ctrl+S", false, app.session != nullptr)) app.Flash("saved (every edit is stored)");
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) app.quit_requested = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    const bool has = app.session != nullptr;
    const std::string undo = has ? "Undo " + app.session->history().UndoLabel() : "Undo";
    const std::string redo = has ? "Redo " + app.session->history().RedoLabel() : "Redo";
    if (ImGui::MenuItem(undo.c_str(), "Ctrl+Z", false, has && app.session->history().CanUndo()))
      app.Report(app.session->Undo()), app.overlay_dirty = true;
    if (ImGui::MenuItem(redo.c_str(), "Ctrl+Shift+Z", false, has && app.session->history().CanRedo()))
      app.Report(app.session->Redo()), app.overlay_dirty = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Go")) {
    if (ImGui::MenuItem("Frame or time...", "Ctrl+G", false, app.session != nullptr)) app.show_goto = true;
    ImGui::Separator();
    NavigationItem(app, "Next keyframe", "PageDown", NavTarget::kKeyframe, true);
    NavigationItem(app, "Previous keyframe", "PageUp", NavTarget::kKeyframe, false);
    NavigationItem(app, "Next keyframe suggestion", "S", NavTarget::kSuggestion, true);
    NavigationItem(app, "Previous keyframe suggestion", "Shift+S", NavTarget::kSuggestion, false);
    NavigationItem(app, "Next weak span", "W", NavTarget::kWeakSpan, true);
    NavigationItem(app, "Previous weak span", "Shift+W", NavTarget::kWeakSpan, false);
    NavigationItem(app, "Next tracking gap", "G", NavTarget::kGap, true);
    NavigationItem(app, "Previous tracking gap", "Shift+G", NavTarget::kGap, false);
    NavigationItem(app, "Next open flag", "N", NavTarget::kFlag, true);
    NavigationItem(app, "Previous open flag", "Shift+N", NavTarget::kFlag, false);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Film strip", nullptr, &app.layout.show_film_strip);
    ImGui::MenuItem("Pose plots", nullptr, &app.layout.show_plots);
    if (ImGui::MenuItem("Fit image", "F")) app.view.fit_pending = true;
    if (ImGui::MenuItem("Actual pixels (100 %)")) {
      app.view.zoom = 1.0f;
      app.view.fit_pending = false;
      app.view.auto_fit = false;
    }
    ImGui::Separator();
    ImGui::TextDisabled("Twin view");
    DrawTwinViewMenu(app);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    if (ImGui::MenuItem("Shortcuts", "?")) app.show_help = true;
    if (ImGui::MenuItem("Workflow guide")) app.show_guide = true;
    if (ImGui::MenuItem("Colour legend")) app.show_legend = true;
    ImGui::Separator();
    if (ImGui::MenuItem("About twinlabel")) app.show_about = true;
    ImGui::EndMenu();
  }
  const std::string title = app.session ? app.project_path + "  [" + app.session->sequence().name + "]"
                                        : std::string("no project");
  ImGui::SameLine(ImGui::GetWindowWidth() - ImGui::CalcTextSize(title.c_str()).x - 16);
  ImGui::TextDisabled("%s", title.c_str());
  ImGui::EndMainMenuBar();
}

// The side panel: a row of sections, two of them with their own row of tabs.
void DrawSidePanel(AppState& app, bool select) {
  LayoutState& l = app.layout;
  if (!ImGui::BeginTabBar("##sections")) return;
  for (int g = 0; g < kNumPanelGroups; ++g) {
    const PanelGroup group = static_cast<PanelGroup>(g);
    if (!LayoutTabItem(app, PanelGroupLabel(group), select && group == l.group)) continue;
    if (!select) l.group = group;
    switch (group) {
      case PanelGroup::kAlign:
        if (ImGui::BeginTabBar("##align")) {
          for (int t = 0; t < kNumAlignTabs; ++t) {
            const AlignTab tab = static_cast<AlignTab>(t);
            if (!LayoutTabItem(app, AlignTabLabel(tab), select && tab == l.align_tab)) continue;
            if (!select) l.align_tab = tab;
            switch (tab) {
              case AlignTab::kPose: DrawPosePanel(app); break;
              case AlignTab::kLandmarks: DrawLandmarkPanel(app); break;
              case AlignTab::kRegister: DrawRegistrationPanel(app); break;
              case AlignTab::kLearned: DrawLearnedPanel(app); break;
              case AlignTab::kContours: DrawContourPanel(app); break;
            }
            ImGui::EndTabItem();
          }
          ImGui::EndTabBar();
        }
        break;
      case PanelGroup::kTwin: DrawStructuresPanel(app); break;
      case PanelGroup::kReview:
        if (ImGui::BeginTabBar("##review")) {
          for (int t = 0; t < kNumReviewTabs; ++t) {
            const ReviewTab tab = static_cast<ReviewTab>(t);
            if (!LayoutTabItem(app, ReviewTabLabel(tab), select && tab == l.review_tab)) continue;
            if (!select) l.review_tab = tab;
            switch (tab) {
              case ReviewTab::kFlags: DrawReviewPanel(app); break;
              case ReviewTab::kProposals: DrawProposalsPanel(app); break;
            }
            ImGui::EndTabItem();
          }
          ImGui::EndTabBar();
        }
        break;
      case PanelGroup::kProject:
        if (ImGui::BeginTabBar("##project")) {
          for (int t = 0; t < kNumProjectTabs; ++t) {
            const ProjectTab tab = static_cast<ProjectTab>(t);
            if (!LayoutTabItem(app, ProjectTabLabel(tab), select && tab == l.project_tab)) continue;
            if (!select) l.project_tab = tab;
            switch (tab) {
              case ProjectTab::kSequences: DrawProjectPanel(app); break;
              case ProjectTab::kJobs: DrawJobsPanel(app); break;
              case ProjectTab::kHistory: DrawHistoryPanel(app); break;
            }
            ImGui::EndTabItem();
          }
          ImGui::EndTabBar();
        }
        break;
    }
    ImGui::EndTabItem();
  }
  ImGui::EndTabBar();
}

// Under the timeline: the film strip and the pose plots as tabs, so that neither falls below the pane.
void DrawBottomTabs(AppState& app, bool select) {
  LayoutState& l = app.layout;
  if (!app.session || (!l.show_film_strip && !l.show_plots)) return;
  if (!ImGui::BeginTabBar("##bottomtabs")) return;
  if (l.show_film_strip && LayoutTabItem(app, "Film strip", select && l.bottom_tab == BottomTab::kFilmStrip)) {
    if (!select) l.bottom_tab = BottomTab::kFilmStrip;
    DrawFilmStripPanel(app);
    ImGui::EndTabItem();
  }
  if (l.show_plots && LayoutTabItem(app, "Pose plots", select && l.bottom_tab == BottomTab::kPlots)) {
    if (!select) l.bottom_tab = BottomTab::kPlots;
    DrawPosePlotsPanel(app);
    ImGui::EndTabItem();
  }
  ImGui::EndTabBar();
}

void DrawLayout(AppState& app) {
  LayoutState& l = app.layout;
  const bool select = l.select_frames > 0;
  if (select) --l.select_frames;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(vp->WorkPos);
  ImGui::SetNextWindowSize(vp->WorkSize);
  const ImGuiWindowFlags host_flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                                      ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoSavedSettings |
                                      ImGuiWindowFlags_NoScrollWithMouse;
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
  ImGui::Begin("##workstation", nullptr, host_flags);
  ImGui::PopStyleVar();
  // The rows below are separated by the style's vertical item spacing (three gaps): counted, so that the status
  // bar ends at the window's bottom edge instead of below it.
  const float gap = ImGui::GetStyle().ItemSpacing.y;
  const float status_h = ImGui::GetFrameHeight() + 6;
  const float splitter = 5.0f;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float min_left = MinSidePanelWidth();
  l.left_width = std::clamp(l.left_width, min_left, std::max(min_left, avail.x - 200.0f));
  const float fixed_h = status_h + splitter + 3 * gap;
  l.bottom_height = std::clamp(l.bottom_height, 60.0f, std::max(60.0f, avail.y - fixed_h - 150.0f));
  const float top_h = std::max(avail.y - fixed_h - l.bottom_height, 50.0f);

  ImGui::BeginChild("##left", ImVec2(l.left_width, top_h), true);
  DrawSidePanel(app, select);
  ImGui::EndChild();
  ImGui::SameLine(0, 0);
  l.left_width += Splitter("##vsplit", true, splitter, top_h);
  ImGui::SameLine(0, 0);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(2, 2));
  ImGui::BeginChild("##viewport", ImVec2(0, top_h), true, ImGuiWindowFlags_NoScrollbar |
                                                              ImGuiWindowFlags_NoScrollWithMouse);
  ImGui::PopStyleVar();
  DrawViewportPanel(app);
  ImGui::EndChild();
  l.bottom_height -= Splitter("##hsplit", false, splitter, avail.x);
  ImGui::BeginChild("##bottom", ImVec2(0, l.bottom_height), true);
  app.layout_report.bottom_pane = CurrentWindowRect();
  DrawTimelinePanel(app);
  DrawBottomTabs(app, select);
  ImGui::EndChild();
  ImGui::BeginChild("##status", ImVec2(0, status_h), false, ImGuiWindowFlags_NoScrollbar);
  app.layout_report.status_bar = CurrentWindowRect();
  DrawStatusBar(app);
  ImGui::EndChild();
  ImGui::End();
  DrawShapeWindow(app);  // floating, over the layout
}

}  // namespace

void DrawWorkstationFrame(AppState& app) {
  app.layout_report = LayoutReport();
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  app.layout_report.window = {vp->Pos.x, vp->Pos.y, vp->Pos.x + vp->Size.x, vp->Pos.y + vp->Size.y};
  HandleShortcuts(app);
  // Opening a project happens in the Project section (its file browser).
  if (app.show_project_browser &&
      (app.layout.group != PanelGroup::kProject || app.layout.project_tab != ProjectTab::kSequences)) {
    app.layout.group = PanelGroup::kProject;
    app.layout.project_tab = ProjectTab::kSequences;
    app.layout.Select();
  }
  DrawMenuBar(app);
  DrawLayout(app);
  DrawHelpOverlay(app);
  DrawWorkflowGuide(app);
  DrawAboutWindow(app);
  DrawLegendWindow(app);
  DrawGotoFrameWindow(app);
}

}  // namespace twinlabel::ui
