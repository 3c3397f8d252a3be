// Registration previews in the workstation: contour snap of the twin at the working pose to the current frame's
// edges (tracking/contour_snap.h), run off the UI thread; the result is shown with its figures, can be previewed
// (held), applied as the working pose, or accepted as a keyframe. Stereo registration needs the right view, which a
// project does not hold yet: it is on the command line (`twinlabel register stereo`).
#include <imgui.h>

#include <chrono>
#include <cmath>
#include <future>
#include <optional>

#include "tracking/contour_snap.h"
#include "ui/panels.h"

namespace twinlabel::ui {
namespace {

// One window, one snap at a time: the state lives with the panel.
struct SnapState {
  std::future<StatusOr<ContourSnapResult>> running;
  bool busy = false;
  std::optional<ContourSnapResult> result;
  Rigid3 start;                 // the working pose the snap started from
  int64_t frame = -1;
  int64_t sequence_id = 0;
  std::string message;
  bool previewing = false;
  Rigid3 before_preview;
};

SnapState& State() {
  static SnapState state;
  return state;
}

void StartSnap(Session& s, SnapState& st) {
  st.start = s.pose();
  st.frame = s.frame();
  st.sequence_id = s.sequence().id;
  st.result.reset();
  st.message = "snapping...";
  st.busy = true;
  // The worker gets copies (and the thread-safe video); it never touches ImGui or the session.
  std::shared_ptr<VideoSource> video = s.video();
  st.running = std::async(std::launch::async, [video, camera = s.camera(), twin = *s.twin(), pose = st.start,
                                               frame = st.frame]() -> StatusOr<ContourSnapResult> {
    auto image = video->Frame(frame);
    if (!image.ok()) return image.status();
    return SnapContour(*image, camera, twin, pose);
  });
}

void DrainSnap(SnapState& st) {
  if (!st.busy || st.running.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  st.busy = false;
  StatusOr<ContourSnapResult> r = st.running.get();
  if (!r.ok()) {
    st.message = "contour snap failed: " + r.status().message();
    return;
  }
  st.result = *r;
  st.message.clear();
}

}  // namespace

void DrawRegistrationPanel(AppState& app) {
  SnapState& st = State();
  DrainSnap(st);
  if (!app.session || !app.session->twin() || !app.session->has_pose() || !app.session->video()) {
    ImGui::TextDisabled("open a sequence with a video and a twin");
    return;
  }
  Session& s = *app.session;
  ImGui::TextWrapped("Contour snap moves the twin so that its silhouette lies on the image edges, starting from the "
                     "working pose (a few mm and degrees off is fine).");
  ImGui::BeginDisabled(st.busy);
  if (ImGui::Button("Snap to contours")) StartSnap(s, st);
  ImGui::EndDisabled();
  if (!st.message.empty()) ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", st.message.c_str());
  if (!st.result) return;

  const ContourSnapResult& r = *st.result;
  const bool same_frame = st.frame == s.frame() && st.sequence_id == s.sequence().id;
  ImGui::Separator();
  ImGui::Text("frame %lld: %d rounds%s", static_cast<long long>(st.frame), r.rounds, r.converged ? ", converged" : "");
  ImGui::Text("edges matched %d of %d contour points", r.matched, r.sampled);
  ImGui::Text("edge distance RMS %.2f -> %.2f px", r.rms_before_px, r.rms_px);
  ImGui::Text("moved %.2f mm, %.2f deg", TranslationDistance(r.cam_from_twin, st.start),
              RotationDistance(r.cam_from_twin, st.start) * 180.0 / M_PI);
  if (!same_frame) {
    ImGui::TextDisabled("the result is for another frame: go back to frame %lld to use it",
                        static_cast<long long>(st.frame));
    return;
  }
  ImGui::Button("Hold to preview");
  const bool held = ImGui::IsItemActive();
  if (held && !st.previewing) {
    st.before_preview = s.pose();
    s.BeginPoseEdit();
    s.UpdatePoseEdit(r.cam_from_twin);
    st.previewing = true;
  } else if (!held && st.previewing) {
    s.UpdatePoseEdit(st.before_preview);
    app.Report(s.EndPoseEdit("contour snap preview"));  // back where it was: no undo step
    st.previewing = false;
  }
  if (st.previewing) return;
  if (ImGui::Button("Use as pose")) app.Report(s.SetPose(r.cam_from_twin, "contour snap"));
  ImGui::SameLine();
  const bool is_keyframe = s.keyframes().count(s.frame()) > 0;
  if (ImGui::Button(is_keyframe ? "Accept into keyframe" : "Accept as keyframe")) {
    if (app.Report(s.SetPose(r.cam_from_twin, "contour snap")) && !is_keyframe)
      app.Report(s.ToggleKeyframe("contour snap"));
    st.result.reset();
  }
  ImGui::SameLine();
  if (ImGui::Button("Discard")) st.result.reset();
}

}  // namespace twinlabel::ui
