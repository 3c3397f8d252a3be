// Help > Colour legend (and the timeline's Legend button): what the timeline's coverage colours, marks and the
// status bar's provenance colours mean. The colours are those of ui/provenance_colors.h.
#include <imgui.h>

#include "ui/panels.h"
#include "ui/provenance_colors.h"

namespace twinlabel::ui {
namespace {

void Swatch(ImU32 color, const char* name, const char* meaning) {
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float h = ImGui::GetTextLineHeight();
  ImGui::GetWindowDrawList()->AddRectFilled(ImVec2(p.x, p.y + 2), ImVec2(p.x + 2 * h, p.y + h - 1), color);
  ImGui::Dummy(ImVec2(2 * h, h));
  ImGui::SameLine();
  ImGui::Text("%-18s", name);
  ImGui::SameLine();
  ImGui::TextDisabled("%s", meaning);
}

const char* ProvenanceMeaning(PoseSource source) {
  switch (source) {
    case PoseSource::kManual: return "an expert's pose";
    case PoseSource::kTrackedForward: return "tracked forward from the previous keyframe";
    case PoseSource::kTrackedBackward: return "tracked backward from the next keyframe";
    case PoseSource::kFused: return "forward and backward tracks blended";
    case PoseSource::kInterpolated: return "bridged without evidence in its own image (W walks them)";
    case PoseSource::kRegisteredIcp: return "a registration to a stereo cloud (ICP / global)";
    case PoseSource::kRegisteredLearned: return "the learned image -> pose network";
    case PoseSource::kImported: return "read from a pose-track JSON";
  }
  return "";
}

}  // namespace

void DrawLegendWindow(AppState& app) {
  if (!app.show_legend) return;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x - 20, vp->WorkPos.y + vp->WorkSize.y - 60),
                          ImGuiCond_Appearing, ImVec2(1.0f, 1.0f));
  if (!ImGui::Begin("Colour legend", &app.show_legend,
                    ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::End();
    return;
  }
  ImGui::TextUnformatted("Timeline coverage (one colour per frame) and status bar:");
  Swatch(kKeyframeColor, "keyframe", "a keyframe (diamond under the coverage)");
  for (int i = 0; i < kNumPoseSources; ++i) {
    const PoseSource source = static_cast<PoseSource>(i);
    if (source == PoseSource::kManual) continue;  // drawn as keyframes
    Swatch(ProvenanceColor(source), PoseSourceName(source), ProvenanceMeaning(source));
  }
  Swatch(kNoPoseColor, "no pose", "not tracked yet");
  ImGui::Separator();
  ImGui::TextUnformatted("Marks:");
  Swatch(kGapLostColor, "lost", "tracking gap: the twin was lost and not found again (G walks the gaps)");
  Swatch(kGapNoContentColor, "no content", "tracking gap: black or blank frames, no pose");
  Swatch(kReacquiredColor, "re-acquired", "a tick: the pose was found again after a loss");
  Swatch(kFlagColor, "open flag", "a bar under the markers: an anomaly flag to review (N walks them)");
  Swatch(kScrubberColor, "current frame", "the scrubber (faint: the frame still shown while decoding)");
  ImGui::Separator();
  ImGui::TextUnformatted("Proposals:");
  ImGui::TextDisabled("the ghost contour (cyan) is a registration's proposal; DOUBTFUL in orange: it did not");
  ImGui::TextDisabled("converge or matched under half of its points, and accepting it takes a second click.");
  ImGui::End();
}

}  // namespace twinlabel::ui
