#include "ui/layout.h"

#include <imgui.h>

#include <algorithm>

#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

// What one row of tabs needs: every label with its frame padding, the spacing between tabs.
template <typename Enum>
float TabRowWidth(int count, const char* (*label_of)(Enum)) {
  const ImGuiStyle& style = ImGui::GetStyle();
  float w = 0;
  for (int i = 0; i < count; ++i)
    w += ImGui::CalcTextSize(label_of(static_cast<Enum>(i)), nullptr, true).x + 2 * style.FramePadding.x;
  return w + style.ItemInnerSpacing.x * static_cast<float>(count - 1);
}

}  // namespace

const char* PanelGroupLabel(PanelGroup group) {
  switch (group) {
    case PanelGroup::kAlign: return "Align";
    case PanelGroup::kTwin: return "Twin";
    case PanelGroup::kReview: return "Review";
    case PanelGroup::kProject: return "Project";
  }
  return "?";
}

const char* AlignTabLabel(AlignTab tab) {
  switch (tab) {
    case AlignTab::kPose: return "Pose";
    case AlignTab::kLandmarks: return "Landmarks";
    case AlignTab::kRegister: return "Register";
    case AlignTab::kLearned: return "Learned";
    case AlignTab::kContours: return "Contours";
  }
  return "?";
}

const char* ReviewTabLabel(ReviewTab tab) {
  switch (tab) {
    case ReviewTab::kFlags: return "Flags";
    case ReviewTab::kProposals: return "Proposals";
  }
  return "?";
}

const char* ProjectTabLabel(ProjectTab tab) {
  switch (tab) {
    case ProjectTab::kSequences: return "Sequences";
    case ProjectTab::kJobs: return "Jobs";
    case ProjectTab::kHistory: return "History";
  }
  return "?";
}

bool LayoutTabItem(AppState& app, const char* label, bool select) {
  const bool open = ImGui::BeginTabItem(label, nullptr, select ? ImGuiTabItemFlags_SetSelected : 0);
  LayoutReport::Tab tab;
  tab.label = label;
  tab.label_width = ImGui::CalcTextSize(label, nullptr, true).x + 2 * ImGui::GetStyle().FramePadding.x;
  tab.tab_width = ImGui::GetItemRectSize().x;
  app.layout_report.tabs.push_back(tab);
  return open;
}

LayoutRect LastItemRect() {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  return {a.x, a.y, b.x, b.y};
}

LayoutRect CurrentWindowRect() {
  const ImVec2 a = ImGui::GetWindowPos(), s = ImGui::GetWindowSize();
  return {a.x, a.y, a.x + s.x, a.y + s.y};
}

float MinSidePanelWidth() {
  const ImGuiStyle& style = ImGui::GetStyle();
  const float row = std::max({TabRowWidth(kNumPanelGroups, &PanelGroupLabel),
                              TabRowWidth(kNumAlignTabs, &AlignTabLabel),
                              TabRowWidth(kNumProjectTabs, &ProjectTabLabel),
                              TabRowWidth(kNumReviewTabs, &ReviewTabLabel)});
  // The child's padding and border on both sides, and room for its vertical scrollbar.
  return row + 2 * (style.WindowPadding.x + style.ChildBorderSize) + style.ScrollbarSize + 4;
}

}  // namespace twinlabel::ui
