// Help > About: the program's version and the versions of the libraries it was built with and runs with.
#include "ui/gl.h"  // before GLFW, so that the GL prototypes are declared
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "labelling/library_versions.h"
#include "ui/panels.h"

namespace twinlabel::ui {

void DrawAboutWindow(AppState& app) {
  if (!app.show_about) return;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (!ImGui::Begin("About twinlabel", &app.show_about,
                    ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::End();
    return;
  }
  ImGui::TextUnformatted("twinlabel 0.1.0: label surgical video with the 3D pose of a patient twin");
  ImGui::Separator();
  static const std::vector<LibraryVersion> versions = [] {
    std::vector<LibraryVersion> v = LibraryVersions();
    v.push_back({"Dear ImGui", IMGUI_VERSION});
    v.push_back({"GLFW", glfwGetVersionString()});
    return v;
  }();
  if (ImGui::BeginTable("##versions", 2, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit)) {
    auto row = [](const std::string& name, const std::string& version) {
      ImGui::TableNextRow();
      ImGui::TableSetColumnIndex(0);
      ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", name.c_str());
      ImGui::TableSetColumnIndex(1);
      ImGui::TextUnformatted(version.c_str());
    };
    for (const LibraryVersion& v : versions) row(v.name, v.version);
    const GLubyte* gl_version = glGetString(GL_VERSION);
    const GLubyte* gl_renderer = glGetString(GL_RENDERER);
    if (gl_version) row("OpenGL", reinterpret_cast<const char*>(gl_version));
    if (gl_renderer) row("GL renderer", reinterpret_cast<const char*>(gl_renderer));
    ImGui::EndTable();
  }
  ImGui::End();
}

}  // namespace twinlabel::ui
