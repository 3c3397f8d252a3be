// Help > Workflow guide: the order of work on a new sequence, each step with where it is in the workstation and
// the command that does it from a shell.
#include <imgui.h>

#include "ui/panels.h"

namespace twinlabel::ui {

void DrawWorkflowGuide(AppState& app) {
  if (!app.show_guide) return;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowBgAlpha(0.96f);
  if (!ImGui::Begin("Workflow guide", &app.show_guide,
                    ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::End();
    return;
  }
  struct Step { const char* title; const char* where; const char* command; };
  static const Step kSteps[] = {
      {"1. Calibrate", "the camera's K and distortion from checkerboard / ChArUco images (or --fov as a guess)",
       "twinlabel calibrate IMAGES_DIR|VIDEO --board B --out CALIB.yaml"},
      {"2. Twin", "describe the twin's meshes, then add the sequence with its video, calibration and twin: "
                  "Project > Sequences",
       "twinlabel twin init MESHES --out T.twin.json; twinlabel new PROJECT --video V --calib C --twin T"},
      {"3. Keyframes", "bring the twin into view (View > Fit twin, Shift+F; anatomical views Shift+1..6), align it "
                       "by hand (drag, Ctrl+drag rolls, wheel, Alt+keys) or with Align > Landmarks / Register / "
                       "Learned, then K; S walks the suggested frames",
       "twinlabel keyframes import PROJECT --poses P.json (keyframes from elsewhere)"},
      {"4. Track", "propagate between keyframes: Project > Jobs > Track sequence, or from a shell beside the GUI",
       "twinlabel track PROJECT"},
      {"5. Review", "Review > Run check, then N walks the flags; W the weak spans, G the gaps; accept, fix or "
                    "exclude each",
       "twinlabel check PROJECT; twinlabel review ..."},
      {"6. Export", "poses and masks of the reviewed frames (open flags keep their frames out)",
       "twinlabel export PROJECT --format regression|bop|csv --out DIR"},
  };
  for (const Step& step : kSteps) {
    ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", step.title);
    ImGui::Indent();
    ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + 520);
    ImGui::TextUnformatted(step.where);
    ImGui::PopTextWrapPos();
    ImGui::TextDisabled("%s", step.command);
    ImGui::Unindent();
  }
  ImGui::Separator();
  ImGui::TextDisabled("Every edit is stored at once and undoable (Ctrl+Z). Help > Shortcuts lists the keys.");
  ImGui::End();
}

}  // namespace twinlabel::ui
