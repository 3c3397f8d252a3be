// Project panel: open (file browser, recent), create a project or add a sequence (video, calibration, twin), pick
// the sequence, and relink a missing video or twin. Every failure is shown and the session stays alive.
#include <imgui.h>

#include <cstring>
#include <filesystem>

#include "ui/file_browser.h"
#include "ui/panels.h"
#include "labelling/project_setup.h"
#include "ui/recent_projects.h"

namespace twinlabel::ui {
namespace {

enum class Target { kNone, kOpen, kVideo, kCalibration, kTwin, kNewProject, kRelinkVideo, kRelinkTwin };

struct ProjectPanelState {
  Target target = Target::kNone;
  FileBrowser browser;
  char video[1024] = {}, calibration[1024] = {}, twin[1024] = {}, project[1024] = {};
  char patient[128] = {};
  int side = 0;
  std::string message;
};

ProjectPanelState& State() {
  static ProjectPanelState state;
  return state;
}

void Browse(Target target, const std::vector<std::string>& suffixes, bool folders) {
  ProjectPanelState& st = State();
  const std::string folder = st.browser.folder();
  st.browser = FileBrowser(suffixes, folders);
  if (!folder.empty()) st.browser.SetFolder(folder);
  st.target = target;
}

void PathField(const char* label, char* buf, size_t size, Target target, const std::vector<std::string>& suffixes,
               bool folders) {
  ImGui::PushID(label);
  // Room for the label and the browse button, so that neither is cut in a narrow side panel.
  const ImGuiStyle& style = ImGui::GetStyle();
  ImGui::SetNextItemWidth(-(ImGui::CalcTextSize(label).x + ImGui::CalcTextSize("...").x + 2 * style.FramePadding.x +
                            style.ItemInnerSpacing.x + style.ItemSpacing.x + 2));
  ImGui::InputText(label, buf, size);
  ImGui::SameLine();
  if (ImGui::Button("...")) Browse(target, suffixes, folders);
  ImGui::PopID();
}

AddSequenceOptions Input(const ProjectPanelState& st) {
  static const char* kSides[] = {"", "left", "right"};
  AddSequenceOptions options;
  options.video_path = st.video;
  options.calibration_path = st.calibration;
  options.twin_path = st.twin;
  options.patient_id = st.patient;
  options.side = kSides[st.side];
  return options;
}

std::string AddSequence(ProjectStore& store, const AddSequenceOptions& options, bool* ok) {
  *ok = false;
  if (!options.Check()) return "choose a video, a calibration and a twin";
  auto result = AddSequenceFromFiles(store, options);
  if (!result.ok()) return result.status().message();
  *ok = true;
  std::string text = "added sequence " + result->sequence.name;
  for (const std::string& w : result->warnings) text += "\n" + w;
  return text;
}

Status CreateProject(const std::string& path, const AddSequenceOptions& options, std::string* message) {
  if (!options.Check()) return Status::Error("choose a video, a calibration and a twin");
  if (std::filesystem::exists(path)) return Status::Error(path + " exists: open it instead");
  auto store = ProjectStore::Create(path);
  if (!store.ok()) return store.status();
  bool ok = false;
  *message = AddSequence(**store, options, &ok);
  store->reset();
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    return Status::Error(*message);
  }
  return Status::Ok();
}

}  // namespace

void DrawProjectPanel(AppState& app) {
  ProjectPanelState& st = State();
  const std::vector<std::string> video_ext = {".mp4", ".mov", ".mkv", ".avi", ".webm", ".m4v"};
  const std::vector<std::string> calib_ext = {".yaml", ".yml", ".xml", ".txt"};
  const std::vector<std::string> twin_ext = {".json", ".ply", ".stl", ".obj", ".glb", ".gltf", ".vtk"};
  if (app.show_project_browser && st.target == Target::kNone) Browse(Target::kOpen, {".twinlabel"}, false);
  app.show_project_browser = false;

  if (ImGui::Button("Open project...")) Browse(Target::kOpen, {".twinlabel"}, false);
  ImGui::SameLine();
  if (ImGui::Button("Recent")) ImGui::OpenPopup("##recent");
  if (ImGui::BeginPopup("##recent")) {
    const auto recent = LoadRecentProjects();
    if (recent.empty()) ImGui::TextDisabled("none yet");
    for (const std::string& p : recent)
      if (ImGui::Selectable(p.c_str())) OpenProject(app, p);
    ImGui::EndPopup();
  }

  if (st.target != Target::kNone) {
    ImGui::Separator();
    ImGui::Text("Choose %s", st.target == Target::kOpen ? "a project (.twinlabel)" : "a file");
    if (st.browser.Draw("##browser", 220)) {
      const std::string path = st.browser.selected();
      auto copy = [&](char* buf) { std::strncpy(buf, path.c_str(), 1023); buf[1023] = 0; };
      switch (st.target) {
        case Target::kOpen: OpenProject(app, path); break;
        case Target::kVideo: copy(st.video); break;
        case Target::kCalibration: copy(st.calibration); break;
        case Target::kTwin: copy(st.twin); break;
        case Target::kNewProject: copy(st.project); break;
        case Target::kRelinkVideo:
        case Target::kRelinkTwin:
          if (app.session) {
            const auto kind = st.target == Target::kRelinkVideo ? LoadProblem::Kind::kVideo : LoadProblem::Kind::kTwin;
            Status s = app.session->Relink(kind, path);
            app.Report(s);
            if (s.ok()) OnSessionChanged(app);
          }
          break;
        case Target::kNone: break;
      }
      st.target = Target::kNone;
    }
    if (ImGui::Button("Cancel##browse")) st.target = Target::kNone;
  }

  ImGui::Separator();
  if (app.session) {
    Session& s = *app.session;
    ImGui::TextWrapped("%s", app.project_path.c_str());
    if (s.store().read_only()) ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1), "read-only: %s", s.store().read_only_reason().c_str());
    if (ImGui::BeginCombo("sequence", s.sequence().name.c_str())) {
      for (const SequenceRecord& seq : s.sequences()) {
        if (ImGui::Selectable(seq.name.c_str(), seq.id == s.sequence().id) && seq.id != s.sequence().id) {
          auto other = Session::Open(app.project_path, std::to_string(seq.id));
          if (other.ok()) {
            app.session = std::move(other).value();
            OnSessionChanged(app);
          } else {
            app.Report(other.status());
          }
          ImGui::EndCombo();
          return;
        }
      }
      ImGui::EndCombo();
    }
    ImGui::Text("%lld frames, %.2f fps, %d x %d", static_cast<long long>(s.frame_count()), s.fps(),
                s.camera().width, s.camera().height);
    ImGui::Text("%zu keyframes, %zu posed frames", s.keyframes().size(), s.frame_poses().size());
    for (const LoadProblem& p : s.problems()) {
      ImGui::PushID(&p);
      ImGui::TextColored(ImVec4(1, 0.45f, 0.35f, 1), "%s", p.message.c_str());
      if (!p.path.empty()) ImGui::TextDisabled("%s", p.path.c_str());
      if (p.kind == LoadProblem::Kind::kVideo && ImGui::Button("Relink video..."))
        Browse(Target::kRelinkVideo, video_ext, true);
      if (p.kind == LoadProblem::Kind::kTwin && ImGui::Button("Relink twin..."))
        Browse(Target::kRelinkTwin, twin_ext, true);
      ImGui::PopID();
    }
  }

  ImGui::Separator();
  ImGui::TextDisabled(app.session ? "Add a sequence / new project" : "New project");
  PathField("video", st.video, sizeof(st.video), Target::kVideo, video_ext, true);
  PathField("calibration", st.calibration, sizeof(st.calibration), Target::kCalibration, calib_ext, false);
  PathField("twin", st.twin, sizeof(st.twin), Target::kTwin, twin_ext, true);
  ImGui::InputText("patient", st.patient, sizeof(st.patient));
  ImGui::Combo("side", &st.side, "unknown\0left\0right\0");
  if (app.session && ImGui::Button("Add sequence to this project")) {
    bool ok = false;
    st.message = AddSequence(app.session->store(), Input(st), &ok);
    if (ok) OpenProject(app, app.project_path);
  }
  PathField("new project", st.project, sizeof(st.project), Target::kNewProject, {".twinlabel"}, false);
  if (ImGui::Button("Create project")) {
    std::string path = st.project;
    if (path.size() < 10 || path.compare(path.size() - 10, 10, ".twinlabel") != 0) path += ".twinlabel";
    std::string detail;
    Status s = CreateProject(path, Input(st), &detail);
    st.message = s.ok() ? "created " + path + ": " + detail : s.message();
    if (s.ok()) OpenProject(app, path);
  }
  if (!st.message.empty()) ImGui::TextWrapped("%s", st.message.c_str());
}

}  // namespace twinlabel::ui
