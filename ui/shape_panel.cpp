#include "ui/shape_panel.h"

#include <imgui.h>

#include <memory>
#include <optional>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"
#include "labelling/twin_prototype_command.h"
#include "tracking/prototype_registration.h"
#include "tracking/registration_metrics.h"
#include "ui/gl.h"
#include "ui/gl_program.h"
#include "ui/residual_view.h"

namespace twinlabel::ui {
namespace {

struct ShapeResult {
  TriangleMesh twin_surface;  // the registered surface, coloured by distance
  PrototypeRegistrationResult registration;
  PointErrors shape;
  double colour_max_mm = 1.0;
};

// One window, one registration at a time: the state lives with the panel, keyed by the project and twin.
struct ShapeState {
  std::string key;  // project path + twin name the result belongs to
  TaskHandle running;                          // the registration task (Jobs tab: "shape registration")
  std::shared_ptr<ShapeResult> running_result;  // filled by the task when it is done
  bool busy = false;
  std::optional<ShapeResult> result;
  std::string message;
  bool mirror = false;
  bool estimate_scale = true;
  bool window_open = false;
  OrbitView view;
  bool view_dirty = true;
  GLuint texture = 0;
  int tex_w = 0, tex_h = 0;
  char ply_path[512] = "shape_residual.ply";
};

ShapeState& State() {
  static ShapeState state;
  return state;
}

std::string KeyOf(const AppState& app) {
  if (!app.session || !app.session->twin()) return {};
  return app.project_path + "\n" + app.session->twin()->name;
}

// The parenchyma, or every structure when the twin has no parenchyma.
TriangleMesh Surface(const PatientTwin& twin) {
  const int i = twin.FindRole(StructureRole::kParenchyma);
  if (i >= 0) return twin.structures[static_cast<size_t>(i)].mesh;
  TriangleMesh all;
  for (const auto& s : twin.structures) all.Append(s.mesh);
  return all;
}

void Start(AppState& app, ShapeState& st) {
  st.busy = true;
  st.result.reset();
  st.message = "registering to the prototype...";
  PrototypeRegistrationOptions options;
  options.mirror_twin = st.mirror;
  options.estimate_scale = st.estimate_scale;
  auto out = std::make_shared<ShapeResult>();
  st.running_result = out;
  st.running = app.tasks.Launch("shape registration", [surface = Surface(*app.session->twin()), options,
                                                       out](Job& job) -> Status {
    job.SetStatusText("registering the twin to the prototype");
    const PatientTwin prototype_twin = MakePrototypeKidney();
    const TriangleMesh& prototype =
        prototype_twin.structures[static_cast<size_t>(prototype_twin.FindRole(StructureRole::kParenchyma))].mesh;
    auto r = RegisterToPrototype(surface, prototype, options);
    if (!r.ok()) return r.status();
    out->twin_surface = surface;
    out->registration = std::move(*r);
    out->shape = SummariseErrors(out->registration.twin_vertex_distance_mm);
    out->colour_max_mm = std::max(1.0, 2.0 * out->shape.rms);
    out->twin_surface.colors = DistanceColors(out->registration.twin_vertex_distance_mm, out->colour_max_mm);
    return Status::Ok();
  });
}

void Drain(ShapeState& st) {
  if (!st.busy || !st.running.job || !st.running.job->IsFinished()) return;
  st.busy = false;
  std::shared_ptr<ShapeResult> r = std::move(st.running_result);
  if (st.running.job->state() != JobState::kDone) {
    st.message = st.running.job->state() == JobState::kCancelled
                     ? "registration to the prototype cancelled"
                     : "registration to the prototype failed: " + st.running.job->error();
    return;
  }
  st.result = std::move(*r);
  st.message.clear();
  st.view_dirty = true;
  st.window_open = true;
}

void ColourBar(double max_mm) {
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float w = std::max(120.0f, ImGui::GetContentRegionAvail().x - 10), h = 12;
  const std::vector<double> stops = {0.0, 0.25 * max_mm, 0.5 * max_mm, 0.75 * max_mm, max_mm};
  const std::vector<Eigen::Vector3f> colours = DistanceColors(stops, max_mm);
  for (size_t i = 0; i + 1 < colours.size(); ++i) {
    auto col = [&](size_t k) {
      return ImGui::GetColorU32(ImVec4(colours[k].x(), colours[k].y(), colours[k].z(), 1));
    };
    const float x0 = p.x + w * static_cast<float>(i) / 4, x1 = p.x + w * static_cast<float>(i + 1) / 4;
    draw->AddRectFilledMultiColor(ImVec2(x0, p.y), ImVec2(x1, p.y + h), col(i), col(i + 1), col(i + 1), col(i));
  }
  ImGui::Dummy(ImVec2(w, h));
  ImGui::Text("0 mm");
  ImGui::SameLine(std::max(60.0f, w - 60));
  ImGui::Text(">= %.1f mm", max_mm);
}

}  // namespace

void DrawShapeSection(AppState& app) {
  ShapeState& st = State();
  Drain(st);
  const std::string key = KeyOf(app);
  if (key != st.key && !st.busy) {  // another project or twin: the old result does not apply
    st.key = key;
    st.result.reset();
    st.message.clear();
    st.window_open = false;
  }
  if (!app.session || !app.session->twin()) return;
  if (!ImGui::CollapsingHeader("Shape vs prototype")) return;
  ImGui::TextWrapped("Registers the twin's parenchyma to the shape prototype (the generator's mean kidney): "
                     "canonical frames, ICP both ways, scale, then non-rigid ICP for the shape difference.");
  ImGui::Checkbox("right kidney (mirror)", &st.mirror);
  ImGui::SameLine();
  ImGui::Checkbox("estimate scale", &st.estimate_scale);
  ImGui::BeginDisabled(st.busy);
  if (ImGui::Button("Register to prototype")) Start(app, st);
  ImGui::EndDisabled();
  if (!st.message.empty()) ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", st.message.c_str());
  if (!st.result) return;
  const PrototypeRegistrationResult& r = st.result->registration;
  ImGui::Text("rigid symmetric RMS %.2f mm (%s ICP), scale %.3f", r.rigid_rms, r.backward ? "backward" : "forward",
              r.scale);
  if (r.has_nonrigid) ImGui::Text("non-rigid RMS %.2f -> %.2f mm", r.nonrigid.rms_before, r.nonrigid.rms_after);
  ImGui::Text("shape difference mean %.2f, max %.2f mm", st.result->shape.mean, st.result->shape.max);
  if (ImGui::Button(st.window_open ? "Hide residual view" : "Show residual view")) st.window_open = !st.window_open;
  // Exports express poses in the prototype's frame through the stored prototype_from_twin; one undo step.
  ImGui::BeginDisabled(r.mirrored || app.session->store().read_only());
  if (ImGui::Button("Store in project")) {
    Session& s = *app.session;
    if (app.Report(s.history().Apply(
            std::make_unique<TwinPrototypeCommand>(s.sequence().twin_id, r.prototype_from_twin)))) {
      s.mutable_twin()->prototype_from_twin = r.prototype_from_twin;
      app.Flash("prototype_from_twin stored (Ctrl+Z undoes)");
    }
  }
  ImGui::EndDisabled();
  if (r.mirrored && ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("a mirrored registration is not rigid: register against a right-kidney prototype instead");
}

void DrawShapeWindow(AppState& app) {
  ShapeState& st = State();
  if (!st.window_open || !st.result) return;
  ImGui::SetNextWindowSize(ImVec2(420, 520), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowPos(ImVec2(app.layout.left_width + 40, 60), ImGuiCond_FirstUseEver);  // over the viewport
  if (!ImGui::Begin("Shape residual", &st.window_open)) {
    ImGui::End();
    return;
  }
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const int side = std::max(64, static_cast<int>(std::min(avail.x, avail.y - 90)));
  if (st.view_dirty || side != st.tex_w) {
    const cv::Mat image = RenderOrbitView(st.result->twin_surface, st.view, side, side);
    UploadBgrTexture(st.texture, st.tex_w, st.tex_h, image.data, image.cols, image.rows, 4, image.step[0]);
    st.view_dirty = false;
  }
  ImGui::ImageButton(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(st.texture)),
                     ImVec2(static_cast<float>(st.tex_w), static_cast<float>(st.tex_h)), ImVec2(0, 0), ImVec2(1, 1), 0);
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
    const ImVec2 d = ImGui::GetIO().MouseDelta;
    if (d.x != 0 || d.y != 0) {
      OrbitByDrag(st.view, d.x, d.y);
      st.view_dirty = true;
    }
  }
  if (ImGui::IsItemHovered() && ImGui::GetIO().MouseWheel != 0) {
    st.view.zoom = std::clamp(st.view.zoom * std::pow(1.1, ImGui::GetIO().MouseWheel), 0.3, 5.0);
    st.view_dirty = true;
  }
  ColourBar(st.result->colour_max_mm);
  ImGui::TextDisabled("drag to turn, wheel to zoom");
  ImGui::SetNextItemWidth(240);
  ImGui::InputText("##ply", st.ply_path, sizeof(st.ply_path));
  ImGui::SameLine();
  if (ImGui::Button("Write PLY")) {
    const Status saved = SavePly(st.ply_path, st.result->twin_surface);
    if (app.Report(saved)) app.Flash(std::string("wrote ") + st.ply_path);
  }
  ImGui::End();
}

}  // namespace twinlabel::ui
