// Proposals panel (Review > Proposals): the sequence's pending keyframe proposals as a queue. The current one is
// the pose preview's cyan ghost over its frame (a grade below high is shown as doubtful, with its reasons). Accept
// stores it as the frame's keyframe, Reject marks it, both through labelling/proposal_commands.h (the code of
// `twinlabel proposals`), one undo step each; after either the next pending proposal is shown. To adjust first, use
// the preview bar's "Use as start" (or edit the pose) and then Accept: the working pose is stored, provenance manual.
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "labelling/keyframe_timing.h"
#include "labelling/proposal_commands.h"
#include "session/learned_preview.h"
#include "session/propose_task.h"
#include "ui/background_jobs.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

constexpr const char* kOwner = "proposal";

struct ProposalsPanelState {
  int64_t shown_id = 0;  // the proposal shown as the preview (0: none)
  char note[256] = "";
  int every = 30;         // Propose: every N frames, or the keyframe suggestions
  bool suggested = true;
  bool with_model = true;  // add the Learned tab's loaded model's starts (when one is loaded)
};

ProposalsPanelState& State() {
  static ProposalsPanelState state;  // one workstation window per process
  return state;
}

std::vector<KeyframeProposalRecord> Pending(AppState& app) {
  if (!app.session) return {};
  auto list = app.session->store().ListKeyframeProposals(app.session->sequence().id, ProposalState::kPending);
  if (!list.ok()) {
    app.Report(list.status());
    return {};
  }
  return *list;
}

double Figure(const KeyframeProposalRecord& p, const char* key) {
  return p.figures.contains(key) && p.figures[key].is_number() ? p.figures[key].get<double>() : 0.0;
}

std::string FiguresText(const KeyframeProposalRecord& p) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "proposal %lld, grade %s, %s start: edge RMS %.2f px, %.0f %% matched, snaps %.1f mm apart",
                static_cast<long long>(p.id), p.grade.c_str(), p.start.c_str(), Figure(p, "edge_rms_px"),
                100 * Figure(p, "matched_share"), Figure(p, "start_spread_mm"));
  return buffer;
}

std::string DoubtText(const KeyframeProposalRecord& p) {
  if (p.grade == "high") return "";
  std::string out = "graded " + p.grade;
  for (const std::string& r : p.reasons) out += "; " + r;
  return out;
}

void Show(AppState& app, const KeyframeProposalRecord& p) {
  GoToFrame(app, p.frame);
  // When the expert opened it, for the time per keyframe (a read-only project just does not time it).
  ProjectStore& store = app.session->store();
  if (!store.read_only() && State().shown_id != p.id)
    app.Report(store.RecordEvent(kOpenProposalAction, FrameTarget(p.sequence_id, p.frame),
                                 "{\"proposal\": " + std::to_string(p.id) + "}"));
  ShowPosePreviewAt(app.preview, p.sequence_id, p.frame, p.cam_from_twin, kOwner, AcceptedProvenance(p, false),
                    FiguresText(p), DoubtText(p));
  State().shown_id = p.id;
}

// The pending proposal shown now (its ghost on the current frame), if it is still pending.
std::optional<KeyframeProposalRecord> Shown(AppState& app, const std::vector<KeyframeProposalRecord>& pending) {
  if (app.preview.owner != kOwner || !app.session || !PosePreviewApplies(app.preview, *app.session)) return std::nullopt;
  for (const KeyframeProposalRecord& p : pending)
    if (p.id == State().shown_id) return p;
  return std::nullopt;
}

// After an accept or reject: the store changed under the session; show the next pending one.
void AfterAction(AppState& app, int64_t frame, const std::string& message) {
  app.Report(app.session->Reload());
  if (app.preview.owner == kOwner) ClearPosePreview(app.preview);
  State().note[0] = '\0';
  app.Flash(message + " (Ctrl+Z undoes)");
  for (const KeyframeProposalRecord& p : Pending(app))
    if (p.frame > frame) return Show(app, p);
  const std::vector<KeyframeProposalRecord> rest = Pending(app);
  if (!rest.empty()) Show(app, rest.front());
  else State().shown_id = 0;
}

}  // namespace

bool StepProposal(AppState& app, bool forward) {
  const std::vector<KeyframeProposalRecord> pending = Pending(app);
  if (pending.empty()) {
    app.Flash("no pending proposal in this sequence (`twinlabel propose`)");
    return false;
  }
  app.layout.group = PanelGroup::kReview;
  app.layout.review_tab = ReviewTab::kProposals;
  app.layout.Select();
  const int64_t here = app.session->frame();
  const std::optional<KeyframeProposalRecord> shown = Shown(app, pending);
  if (!shown) {
    // Nothing shown yet: the first at or after (before) the current frame.
    if (forward) {
      for (const KeyframeProposalRecord& p : pending)
        if (p.frame >= here) return Show(app, p), true;
      return Show(app, pending.front()), true;
    }
    for (auto it = pending.rbegin(); it != pending.rend(); ++it)
      if (it->frame <= here) return Show(app, *it), true;
    return Show(app, pending.back()), true;
  }
  size_t i = 0;
  while (pending[i].id != shown->id) ++i;
  const size_t n = pending.size();
  Show(app, pending[forward ? (i + 1) % n : (i + n - 1) % n]);
  return true;
}

bool AcceptShownProposal(AppState& app) {
  if (!app.session) return false;
  Session& s = *app.session;
  const std::optional<KeyframeProposalRecord> p = Shown(app, Pending(app));
  if (!p) return false;
  // Adjusted: the expert moved the working pose of the proposal's frame (a draft) away from the proposal.
  std::optional<Rigid3> adjusted;
  if (s.frame() == p->frame && s.has_pose() && s.pose_origin() == PoseOrigin::kDraft &&
      (TranslationDistance(s.pose(), p->cam_from_twin) > 1e-6 || RotationDistance(s.pose(), p->cam_from_twin) > 1e-9))
    adjusted = s.pose();
  const Status status = AcceptProposal(s.store(), s.history(), p->id, adjusted, State().note);
  if (!app.Report(status)) return false;
  AfterAction(app, p->frame,
              "proposal of frame " + std::to_string(p->frame) + (adjusted ? " accepted as adjusted" : " accepted"));
  return true;
}

bool RejectShownProposal(AppState& app) {
  if (!app.session) return false;
  const std::optional<KeyframeProposalRecord> p = Shown(app, Pending(app));
  if (!p) return false;
  if (!app.Report(RejectProposal(app.session->store(), app.session->history(), p->id, State().note))) return false;
  AfterAction(app, p->frame, "proposal of frame " + std::to_string(p->frame) + " rejected");
  return true;
}

void DrawProposalsPanel(AppState& app) {
  if (!app.session) {
    ImGui::TextDisabled("no project");
    return;
  }
  ProposalsPanelState& st = State();
  // Propose in the background (`twinlabel propose`: starts from the tracked poses, plus the pose network's when
  // the Learned tab has a model loaded and "with the model" is on, as --model).
  const LearnedState& learned = Learned(app);
  const bool have_model = learned.network != nullptr && !learned.model_path.empty();
  const bool proposing = JobRunning(app, kProposeTask);
  ImGui::BeginDisabled(proposing);
  if (ImGui::Button(proposing ? "Proposing..." : "Propose")) {
    ProposalFrameSelection selection;
    if (st.suggested) selection.suggested = true;
    else selection.every = st.every;
    ProposeOptions options;
    if (have_model && st.with_model) {
      options.model_path = learned.model_path;
      options.card_path = learned.card_path;
    }
    StartProposeJob(app, selection, options);
  }
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("snap the tracked poses of the chosen frames%s onto the image and store them as pending "
                      "proposals (as `twinlabel propose`)",
                      have_model && st.with_model ? " and the loaded model's predictions" : "");
  ImGui::SameLine();
  ImGui::Checkbox("suggested frames", &st.suggested);
  if (!st.suggested) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(80);
    ImGui::InputInt("every N", &st.every);
    st.every = std::max(1, st.every);
  }
  ImGui::SameLine();
  ImGui::BeginDisabled(!have_model);
  bool with_model = have_model && st.with_model;
  if (ImGui::Checkbox("with the model", &with_model)) st.with_model = with_model;
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip(have_model ? "also start from the predictions of %s (the Learned tab's model)"
                                 : "load a pose network in the Learned tab to start from its predictions too%s",
                      have_model ? std::filesystem::path(learned.model_path).filename().c_str() : "");
  ImGui::Separator();
  const std::vector<KeyframeProposalRecord> pending = Pending(app);
  const std::optional<KeyframeProposalRecord> shown = Shown(app, pending);
  ImGui::TextDisabled("%zu pending  (P / Shift+P: next / previous, Enter: accept, X: reject)", pending.size());
  if (pending.empty()) {
    ImGui::TextWrapped("No pending proposal: Propose above, or `twinlabel propose PROJECT --every N` (or "
                       "--suggested, --model M) proposes keyframes from the tracked poses or a learned model.");
    return;
  }
  if (ImGui::Button("< Prev")) StepProposal(app, false);
  ImGui::SameLine();
  if (ImGui::Button("Next >")) StepProposal(app, true);
  if (shown) {
    ImGui::SameLine();
    if (ImGui::Button("Accept")) AcceptShownProposal(app);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("store it as the keyframe of frame %lld (the working pose when you adjusted it)",
                        static_cast<long long>(shown->frame));
    ImGui::SameLine();
    if (ImGui::Button("Reject")) RejectShownProposal(app);
    ImGui::InputTextWithHint("##proposal_note", "note (optional)", st.note, sizeof st.note);
    ImGui::TextWrapped("%s", FiguresText(*shown).c_str());
    for (const std::string& r : shown->reasons) ImGui::BulletText("%s", r.c_str());
  }
  ImGui::Separator();
  const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY | ImGuiTableFlags_SizingFixedFit |
                                ImGuiTableFlags_BordersInnerV;
  if (ImGui::BeginTable("##proposals", 4, flags, ImVec2(0, 0))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("frame");
    ImGui::TableSetupColumn("grade");
    ImGui::TableSetupColumn("RMS px");
    ImGui::TableSetupColumn("start");
    ImGui::TableHeadersRow();
    for (const KeyframeProposalRecord& p : pending) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      char label[48];
      std::snprintf(label, sizeof label, "%lld##p%lld", static_cast<long long>(p.frame), static_cast<long long>(p.id));
      if (ImGui::Selectable(label, shown && shown->id == p.id, ImGuiSelectableFlags_SpanAllColumns)) Show(app, p);
      ImGui::TableNextColumn();
      const ImVec4 color = p.grade == "high"     ? ImVec4(0.55f, 0.85f, 0.55f, 1)
                           : p.grade == "review" ? ImVec4(1.0f, 0.8f, 0.4f, 1)
                                                 : ImVec4(1.0f, 0.45f, 0.35f, 1);
      ImGui::TextColored(color, "%s", p.grade.c_str());
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", Figure(p, "edge_rms_px"));
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(p.start.c_str());
    }
    ImGui::EndTable();
  }
}

}  // namespace twinlabel::ui
