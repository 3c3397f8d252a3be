// Film strip: frames around the current one (every `step` frames) with the twin overlay at each frame's own
// stored pose, rendered into separate renderer slots. Click a thumbnail to go there.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "session/thumbnail_fetcher.h"
#include "ui/gl.h"
#include "ui/gl_program.h"
#include "ui/panels.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

constexpr int kThumbs = 7;
constexpr int kThumbWidth = 160;

struct Thumb {
  unsigned int texture = 0;
  int w = 0, h = 0;
};

struct FilmStrip {
  const Session* session = nullptr;
  std::unique_ptr<ThumbnailFetcher> fetcher;
  std::map<int64_t, Thumb> thumbs;
  std::vector<int64_t> requested;
  int step = 5;
  std::map<int64_t, Rigid3> rendered_pose;  // slot content per frame
  ~FilmStrip() { Clear(); }
  void Clear() {
    for (auto& [f, t] : thumbs) glDeleteTextures(1, &t.texture);
    thumbs.clear();
    requested.clear();
    rendered_pose.clear();
  }
};

}  // namespace

void DrawFilmStripPanel(AppState& app) {
  if (!app.film_strip) app.film_strip = std::make_shared<FilmStrip>();
  FilmStrip& strip = *static_cast<FilmStrip*>(app.film_strip.get());
  if (!app.session || !app.session->video()) {
    strip.fetcher.reset();
    strip.Clear();
    strip.session = nullptr;
    return;
  }
  Session& s = *app.session;
  if (strip.session != &s) {
    strip.fetcher = std::make_unique<ThumbnailFetcher>(s.video(), kThumbWidth);
    strip.Clear();
    strip.session = &s;
  }
  ImGui::SetNextItemWidth(120);
  if (ImGui::SliderInt("step", &strip.step, 1, 50)) strip.requested.clear();
  std::vector<int64_t> frames;
  for (int i = -kThumbs / 2; i <= kThumbs / 2; ++i) {
    const int64_t f = s.frame() + static_cast<int64_t>(i) * strip.step;
    if (f >= 0 && f < s.frame_count()) frames.push_back(f);
  }
  if (frames != strip.requested) {
    std::vector<int64_t> missing;
    for (int64_t f : frames)
      if (!strip.thumbs.count(f)) missing.push_back(f);
    strip.fetcher->Request(missing);
    strip.requested = frames;
    // Drop thumbnails far from the strip.
    for (auto it = strip.thumbs.begin(); it != strip.thumbs.end();) {
      if (std::find(frames.begin(), frames.end(), it->first) == frames.end() && strip.thumbs.size() > 3 * kThumbs) {
        glDeleteTextures(1, &it->second.texture);
        it = strip.thumbs.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (FetchedFrame& done : strip.fetcher->Poll()) {
    if (!done.error.empty()) continue;
    Thumb& t = strip.thumbs[done.index];
    UploadBgrTexture(t.texture, t.w, t.h, done.image.data, done.image.cols, done.image.rows, done.image.channels(),
                     done.image.step);
  }
  const CameraModel pinhole = s.camera().WithoutDistortion();
  // Thumbnails as large as the pane allows (at most their decoded width), so that the strip and the frame numbers
  // under it are never below the pane's edge.
  const ImGuiStyle& style = ImGui::GetStyle();
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float aspect = pinhole.width > 0 && pinhole.height > 0 ? static_cast<float>(pinhole.height) / pinhole.width
                                                               : 0.75f;
  const float fit_h = avail.y - ImGui::GetTextLineHeightWithSpacing() - style.ItemSpacing.y;
  const float fit_w = (avail.x - style.ItemSpacing.x * (kThumbs - 1)) / kThumbs;
  const float thumb_w = std::max(24.0f, std::min({static_cast<float>(kThumbWidth), fit_w, fit_h / aspect}));
  LayoutRect strip_rect{1e9f, 1e9f, -1e9f, -1e9f};
  for (size_t i = 0; i < frames.size(); ++i) {
    const int64_t f = frames[i];
    ImGui::PushID(static_cast<int>(f));
    if (i > 0) ImGui::SameLine();
    ImGui::BeginGroup();
    auto it = strip.thumbs.find(f);
    const float w = std::floor(thumb_w), h = std::floor(thumb_w * aspect);
    const ImVec2 p0 = ImGui::GetCursorScreenPos(), p1(p0.x + w, p0.y + h);
    if (ImGui::InvisibleButton("##thumb", ImVec2(w, h))) GoToFrame(app, f);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    if (it != strip.thumbs.end())
      dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(it->second.texture)), p0, p1);
    else
      dl->AddRectFilled(p0, p1, IM_COL32(40, 40, 44, 255));
    // Overlay at this frame's own pose (the working pose for the current frame).
    std::optional<Rigid3> pose = f == s.frame() && s.has_pose() ? std::optional<Rigid3>(s.pose()) : s.StoredPose(f);
    if (pose && s.twin() && app.view.show_overlay) {
      const int slot = 1 + static_cast<int>(i);
      const CameraModel thumb_cam = pinhole.Scaled(w / pinhole.width, w / pinhole.width);
      auto rendered = strip.rendered_pose.find(slot);
      if (rendered == strip.rendered_pose.end() || !rendered->second.IsApprox(*pose, 1e-12, 1e-12) ||
          app.renderer->width(slot) != thumb_cam.width || app.overlay_dirty) {
        TwinRenderOptions options;
        options.mode = app.view.mode == RenderMode::kSilhouette ? RenderMode::kSilhouette : RenderMode::kSolid;
        options.contour_px = 1;
        options.styles = app.styles;
        app.renderer->Render(thumb_cam, *pose, options, slot);
        strip.rendered_pose[slot] = *pose;
      }
      dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(app.renderer->texture(slot))), p0, p1,
                   ImVec2(0, 0), ImVec2(1, 1), IM_COL32(255, 255, 255, 150));
    }
    const bool key = s.keyframes().count(f) > 0;
    if (f == s.frame()) dl->AddRect(p0, p1, IM_COL32(255, 80, 80, 255), 0, 0, 2.0f);
    else if (key) dl->AddRect(p0, p1, IM_COL32(255, 200, 40, 255), 0, 0, 2.0f);
    ImGui::Text("%lld%s", static_cast<long long>(f), key ? " K" : "");
    ImGui::EndGroup();
    const LayoutRect r = LastItemRect();
    strip_rect = {std::min(strip_rect.x0, r.x0), std::min(strip_rect.y0, r.y0), std::max(strip_rect.x1, r.x1),
                  std::max(strip_rect.y1, r.y1)};
    ImGui::PopID();
  }
  if (!frames.empty()) app.layout_report.film_strip = strip_rect;
}

}  // namespace twinlabel::ui
