// The Learned tab: load an image -> pose network (ONNX + model card), preview its pose of the current frame live
// while scrubbing (ghost overlay, session/pose_preview.h), and run it over the sequence as a background job whose
// errors against the labels appear on the pose plots; the poses are stored (registered_learned) only on request.
// The logic is in session/learned_preview.h.
#include <imgui.h>

#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "session/learned_preview.h"
#include "ui/background_jobs.h"
#include "ui/file_browser.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

namespace fs = std::filesystem;

struct PanelState {
  char model[1024] = {};
  char card[1024] = {};
  bool initialised = false;
  bool browsing = false;
  FileBrowser browser{{".onnx"}};
};

// Greyed text that wraps at the panel's edge (the panel is narrow).
void HintWrapped(const char* text) {
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
  ImGui::TextWrapped("%s", text);
  ImGui::PopStyleColor();
}

PanelState& Panel() {
  static PanelState state;
  return state;
}

// The shipped model, looked for beside the working folder and the executable (build-*/app/twinlabel).
std::string DefaultModel() {
  std::vector<fs::path> candidates = {fs::current_path() / "tools/train/model/pose_net.onnx"};
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    exe[n] = 0;
    candidates.push_back(fs::path(exe).parent_path() / "../../tools/train/model/pose_net.onnx");
  }
  std::error_code ec;
  for (const fs::path& p : candidates)
    if (fs::exists(p, ec)) return fs::weakly_canonical(p, ec).string();
  return "";
}

void ModelSection(AppState& app, LearnedState& st, PanelState& ps) {
  if (!ps.initialised) {
    ps.initialised = true;
    std::string model = app.session ? app.session->UiState("learned_model").value_or("") : "";
    if (model.empty()) model = DefaultModel();
    std::strncpy(ps.model, model.c_str(), sizeof(ps.model) - 1);
  }
  ImGui::TextDisabled("model (ONNX)");
  ImGui::SetNextItemWidth(-60);
  ImGui::InputText("##model", ps.model, sizeof(ps.model));
  ImGui::SameLine();
  if (ImGui::Button("...")) {
    ps.browsing = !ps.browsing;
    if (ps.browsing && ps.model[0]) ps.browser.SetFolder(fs::path(ps.model).parent_path().string());
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("browse for an .onnx file");
  if (ps.browsing && ps.browser.Draw("##onnx", 160)) {
    std::strncpy(ps.model, ps.browser.selected().c_str(), sizeof(ps.model) - 1);
    ps.browsing = false;
  }
  ImGui::SetNextItemWidth(-60);
  ImGui::InputTextWithHint("##card", "card (default: <model>.card.json)", ps.card, sizeof(ps.card));
  ImGui::SameLine();
  if (ImGui::Button("Load")) {
    if (app.Report(LoadLearnedModel(app, ps.model, ps.card)) && app.session)
      app.Report(app.session->SaveUiState("learned_model", ps.model));
  }
  if (st.network) {
    ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.5f, 1), "loaded: %s", fs::path(st.model_path).filename().c_str());
    ImGui::TextWrapped("%s", st.model_message.c_str());
    if (!st.network->card().training_summary.empty() && ImGui::TreeNode("training")) {
      ImGui::TextWrapped("%s", st.network->card().training_summary.c_str());
      ImGui::TreePop();
    }
  } else if (!st.model_message.empty()) {
    ImGui::TextColored(ImVec4(1, 0.45f, 0.45f, 1), "%s", st.model_message.c_str());
  }
}

void LiveSection(AppState& app, LearnedState& st) {
  ImGui::Separator();
  ImGui::BeginDisabled(!st.network);
  ImGui::Checkbox("Live preview", &st.live);
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("run the network on the current frame while scrubbing; its pose is the cyan ghost");
  if (!st.live || !st.last) return;
  const LearnedPreviewResult& r = *st.last;
  ImGui::Text("frame %lld: network %.1f ms, decode %.1f ms", static_cast<long long>(st.last_frame), r.ms,
              r.decode_ms);
  ImGui::Text("request -> result %.1f ms", st.last_latency_ms);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("queue wait + decode + network; the ghost is drawn at the next UI frame");
  if (st.worker)
    ImGui::TextDisabled("%llu predictions, %llu replaced while busy",
                        static_cast<unsigned long long>(st.worker->completed()),
                        static_cast<unsigned long long>(st.worker->dropped()));
  if (!r.error.empty()) ImGui::TextColored(ImVec4(1, 0.45f, 0.45f, 1), "%s", r.error.c_str());
  if (r.error.empty() && r.range.outside) {
    // As `register learned` flags it: the model may be used on another anatomy or camera than it was trained on.
    ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.2f, 1.0f), "outside the model's training data");
    if (ImGui::IsItemHovered()) {
      std::string reasons;
      for (const std::string& line : r.range.reasons) reasons += line + "\n";
      ImGui::SetTooltip("%sthe model may be used on another anatomy or camera than it was trained on",
                        reasons.c_str());
    }
  } else if (r.error.empty() && !r.range.distribution_known) {
    ImGui::TextDisabled("the model's card has no training distribution: range not checked");
  }
  if (app.session && !PosePreviewApplies(app.preview, *app.session) && st.last_frame == app.session->frame() &&
      r.error.empty())
    HintWrapped("accepted or discarded: the next frame gets a new one");
}

void BatchSection(AppState& app, LearnedState& st) {
  ImGui::Separator();
  const bool running = JobRunning(app, kLearnedBatchJob);
  ImGui::SetNextItemWidth(90);
  ImGui::InputInt("every Nth frame", &st.batch_stride);
  st.batch_stride = std::max(st.batch_stride, 1);
  ImGui::Checkbox("Store as registered_learned poses", &st.batch_write);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("like `register learned --write`: each predicted frame's stored pose is replaced "
                      "(keyframes are kept); off: predictions are only compared with the labels");
  ImGui::BeginDisabled(running || !st.network);
  if (ImGui::Button("Run over the sequence")) StartLearnedBatchJob(app, {st.batch_stride, st.batch_write});
  ImGui::EndDisabled();
  for (const TaskInfo& t : app.tasks.List()) {
    if (t.name != kLearnedBatchJob || t.finished()) continue;
    ImGui::PushID(static_cast<int>(t.id));
    ImGui::ProgressBar(static_cast<float>(t.progress), ImVec2(-70, 0));
    ImGui::SameLine();
    ImGui::BeginDisabled(t.cancel_requested);
    if (ImGui::Button("Cancel")) app.tasks.Cancel(t.id);
    ImGui::EndDisabled();
    ImGui::PopID();
  }
  if (!st.batch || !app.session || st.batch_sequence_id != app.session->sequence().id) return;
  const LearnedBatchResult& b = *st.batch;
  int64_t labelled = 0;
  const PoseError e = b.MeanError(&labelled);
  ImGui::TextWrapped("%zu frames in %.1f s: %.1f fps, network %.1f ms/frame", b.frames.size(), b.wall_s,
                     b.FramesPerSecond(), b.MeanMs());
  if (const int64_t outside = b.FramesOutsideTrainingRange(); outside > 0) {
    const LearnedFrameResult* first = nullptr;
    for (const LearnedFrameResult& f : b.frames)
      if (f.range.outside && !first) first = &f;
    ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.2f, 1.0f), "%lld frames outside the model's training data",
                       static_cast<long long>(outside));
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("frame %lld: %s\nthe model may be used on another anatomy or camera than it was trained on",
                        static_cast<long long>(first->frame), first->range.reasons.front().c_str());
  }
  if (labelled) {
    ImGui::Text("against %lld labelled frames (mean):", static_cast<long long>(labelled));
    ImGui::Text("  translation %.1f mm, rotation %.1f deg", e.translation_mm, e.rotation_deg);
    ImGui::Text("  vertex %.1f mm", e.vertex_mm);
    const LearnedFrameResult* worst = nullptr;
    for (const LearnedFrameResult& f : b.frames)
      if (f.error && (!worst || f.error->vertex_mm > worst->error->vertex_mm)) worst = &f;
    if (worst && ImGui::Button(("Go to worst frame (" + std::to_string(worst->frame) + ")").c_str()))
      GoToFrame(app, worst->frame);
    ImGui::TextDisabled("per-frame errors: pose plots");
  } else {
    ImGui::TextDisabled("no labelled frames to compare with");
  }
  ImGui::TextDisabled(st.batch_written ? "stored as registered_learned" : "not stored");
  if (ImGui::Button("Clear error plots"))
    std::erase_if(app.extra_plots, [](const ExtraPlotSeries& p) { return p.owner == "learned"; });
}

}  // namespace

void DrawLearnedPanel(AppState& app) {
  LearnedState& st = Learned(app);
  PanelState& ps = Panel();
  if (!app.session || !app.session->twin() || !app.session->video()) {
    ImGui::TextDisabled("open a sequence with a video and a twin");
    return;
  }
  ImGui::TextWrapped("An image -> pose network proposes the twin's pose from the frame alone; its proposal is the "
                     "cyan ghost, accepted or used as a start from the bar under the image.");
  ModelSection(app, st, ps);
  LiveSection(app, st);
  BatchSection(app, st);
}

}  // namespace twinlabel::ui
