#include "ui/workstation.h"

#include "ui/gl.h"  // before GLFW, so that the GL prototypes are declared
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/log.h"
#include "core/rasterizer.h"
#include "session/learned_preview.h"
#include "ui/background_jobs.h"
#include "ui/contour_view.h"
#include "ui/gl.h"
#include "ui/gl_program.h"
#include "ui/glfw_input.h"
#include "ui/idle_throttle.h"
#include "ui/input_script.h"
#include "ui/layout_settings.h"
#include "ui/panels.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

// A key or mouse button held down (as ImGui last saw it): a drag or a held arrow key is use, even without events.
bool AnyInputHeld() {
  const ImGuiIO& io = ImGui::GetIO();
  for (bool down : io.MouseDown)
    if (down) return true;
  for (bool down : io.KeysDown)
    if (down) return true;
  return false;
}

double NowSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// Takes the finished decode, if any, into the frame texture. While the scrubber is dragged and a scrub proxy is
// open, proxy frames are shown instead (one cheap decode each); the exact frame is requested when the drag stops.
void PumpDecoder(AppState& app) {
  if (!app.fetcher || !app.session) return;
  auto upload = [&app](const FetchedFrame& done) {
    app.last_decode_ms = done.decode_ms;
    if (!done.error.empty()) {
      app.frame_error = "frame " + std::to_string(done.index) + ": " + done.error;
    } else {
      const cv::Mat& img = done.image;
      UploadBgrTexture(app.frame_texture, app.frame_tex_w, app.frame_tex_h, img.data, img.cols, img.rows,
                       img.channels(), img.step);
      app.frame_error.clear();
    }
    app.shown_frame = done.index;
  };
  if (app.scrubbing && app.proxy_fetcher) {
    if (app.proxy_requested != app.session->frame()) {
      app.proxy_requested = app.session->frame();
      app.proxy_fetcher->Request(app.proxy_requested);
    }
    if (std::optional<FetchedFrame> done = app.proxy_fetcher->Poll(); done && done->error.empty()) {
      upload(*done);
      app.showing_proxy = true;
      app.requested_frame = -1;  // the exact frame replaces it after the drag
    }
    return;
  }
  app.proxy_requested = -1;
  if (app.requested_frame != app.session->frame()) {
    app.requested_frame = app.session->frame();
    app.fetcher->Request(app.requested_frame);
  }
  // Only the frame asked for last is shown (a decode finished for an earlier request is dropped).
  if (std::optional<FetchedFrame> done = app.fetcher->Poll(); done && done->index == app.requested_frame) {
    upload(*done);
    app.showing_proxy = false;
  }
}

// Twice a second: poses that another process (`twinlabel track` beside the GUI) committed are shown.
void PollOutsideChanges(AppState& app) {
  if (!app.session || app.now_s - app.last_outside_check_s < 0.5) return;
  app.last_outside_check_s = app.now_s;
  StatusOr<bool> reloaded = app.session->ReloadIfChangedElsewhere();
  if (!reloaded.ok()) app.Report(reloaded.status());
  else if (*reloaded) app.Flash("the project was changed by another program: poses and keyframes re-read");
}

void AdvancePlayback(AppState& app, double dt) {
  if (!app.session || !app.timeline.playing) return;
  const double fps = app.session->fps();
  app.timeline.play_clock_s += dt;
  const int64_t steps = static_cast<int64_t>(app.timeline.play_clock_s * fps);
  if (steps <= 0) return;
  app.timeline.play_clock_s -= steps / fps;
  int64_t next = app.session->frame() + steps;
  if (next >= app.session->frame_count()) {
    next = app.session->frame_count() - 1;
    app.timeline.playing = false;
  }
  GoToFrame(app, next);
}

void SaveScreenshot(const std::string& path, int width, int height) {
  std::vector<uint8_t> rgba(static_cast<size_t>(width) * height * 4);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  cv::Mat img(height, width, CV_8UC4, rgba.data()), bgr;
  cv::flip(img, img, 0);
  cv::cvtColor(img, bgr, cv::COLOR_RGBA2BGR);
  if (!cv::imwrite(path, bgr)) std::fprintf(stderr, "twinlabel: cannot write screenshot %s\n", path.c_str());
}

// Next to a screenshot: where the image of the current frame lies in it (screenshot pixels, top-left origin),
// the frame and the working pose, so that tests can compare the overlay with an independent rendering.
void SaveScreenshotInfo(const AppState& app, const std::string& path) {
  std::FILE* f = std::fopen((path + ".json").c_str(), "w");
  if (!f) return;
  const ViewState& v = app.view;
  const int img_w = app.session && app.session->has_camera() ? app.session->camera().width : 0;
  const int img_h = app.session && app.session->has_camera() ? app.session->camera().height : 0;
  const float x0 = v.canvas_x + v.pan_x, y0 = v.canvas_y + v.pan_y;
  std::fprintf(f, "{\"frame\": %lld, \"image_size\": [%d, %d], \"zoom\": %.6f,\n",
               static_cast<long long>(app.session ? app.session->frame() : -1), img_w, img_h, v.zoom);
  std::fprintf(f, " \"image_rect\": [%.2f, %.2f, %.2f, %.2f],\n", x0, y0, x0 + img_w * v.zoom, y0 + img_h * v.zoom);
  std::fprintf(f, " \"canvas_rect\": [%.2f, %.2f, %.2f, %.2f]", v.canvas_x, v.canvas_y, v.canvas_x + v.canvas_w,
               v.canvas_y + v.canvas_h);
  if (app.session && app.session->has_pose()) {
    const Rigid3& p = app.session->pose();
    std::fprintf(f, ",\n \"cam_from_twin\": {\"q_wxyz\": [%.9f, %.9f, %.9f, %.9f], \"t\": [%.6f, %.6f, %.6f]}",
                 p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z(), p.translation.x(),
                 p.translation.y(), p.translation.z());
  }
  std::fprintf(f, "}\n");
  std::fclose(f);
  // The CPU rasterizer's mask of the visible structures at the working pose (image pixels, 0/255): an independent
  // answer to where the GL overlay must appear.
  if (!app.session || !app.session->twin() || !app.session->has_pose() || img_w == 0) return;
  RasterOptions raster;
  for (size_t i = 0; i < app.styles.size(); ++i)
    if (app.styles[i].visible) raster.structures.push_back(static_cast<int>(i));
  if (raster.structures.empty()) return;
  const RasterImage image =
      Rasterize(app.session->camera().WithoutDistortion(), app.session->pose(), *app.session->twin(), raster);
  std::vector<uint8_t> mask = image.Mask();
  cv::imwrite(path + ".mask.png", cv::Mat(img_h, img_w, CV_8UC1, mask.data()));
}

void SaveUiStateOnExit(AppState& app) {
  if (!app.session) return;
  // Leaving anyway: a project that cannot take the view state (read-only, locked) is logged, not fatal.
  for (const auto& [key, value] :
       {std::pair<std::string, std::string>{"frame", std::to_string(app.session->frame())},
        // A fitted view is kept as "fit", so that the next run fits the image into its own window size.
        {"zoom", app.view.auto_fit ? std::string("fit") : std::to_string(app.view.zoom)},
        {"pan", std::to_string(app.view.pan_x) + " " + std::to_string(app.view.pan_y)}}) {
    if (Status s = app.session->SaveUiState(key, value); !s.ok())
      Log().warn("the view state ({}) was not saved: {}", key, s.message());
  }
}

}  // namespace

int RunWorkstation(const WorkstationOptions& options) {
  std::unique_ptr<ScriptPlayer> script;
  if (!options.script_path.empty()) {
    auto commands = LoadInputScript(options.script_path);
    if (!commands.ok()) {
      std::fprintf(stderr, "twinlabel: %s\n", commands.status().message().c_str());
      return 2;
    }
    script = std::make_unique<ScriptPlayer>(std::move(commands).value());
  }
  glfwSetErrorCallback([](int code, const char* text) { std::fprintf(stderr, "glfw %d: %s\n", code, text); });
  if (!glfwInit()) {
    std::fprintf(stderr, "twinlabel: cannot open a window (no display? try xvfb-run)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GL_TRUE);
  GLFWwindow* window = glfwCreateWindow(options.width, options.height, "twinlabel", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "twinlabel: cannot create an OpenGL 3.3 window\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(options.vsync ? 1 : 0);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // fixed layout; per-project state lives in the store
  ImGui::StyleColorsDark();
  // Our own callbacks queue the events and hand them over a frame at a time, so that a press and release within
  // one slow frame are both seen (ImGui 1.86 has no input queue of its own).
  ImGui_ImplGlfw_InitForOpenGL(window, false);
  GlfwInput input;
  input.Install(window);
  input.IgnoreWindowEvents(script != nullptr);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  int exit_code = 0;
  {
    AppState app;
    app.author = options.author;
    app.force_overlay_render = options.force_overlay_render;
    app.force_coarse_overlay = options.force_coarse_overlay;
    app.step_forward.set_options(options.stepping);
    app.step_back.set_options(options.stepping);
    app.renderer = std::make_unique<TwinRenderer>();
    LoadLayoutSettings(app.layout);
    if (!options.project.empty()) OpenProject(app, options.project);
    else app.show_project_browser = true;
    app.view.show_overlay = options.show_overlay;

    std::ofstream frame_times;
    if (!options.frame_times_path.empty()) frame_times.open(options.frame_times_path);
    double last = NowSeconds();
    int frame_number = 0;
    // Frames are capped while nobody uses the window (ui/idle_throttle.h); never under a script, a frame-rate
    // measurement or a fixed frame count, whose frames are the point.
    const bool may_idle = !script && options.frame_times_path.empty() && options.max_frames <= 0;
    IdleThrottle throttle;
    bool active = true;
    while (!glfwWindowShouldClose(window) && !app.quit_requested) {
      const double wait_s = may_idle ? throttle.Wait(NowSeconds(), active) : 0.0;
      if (wait_s > 0) glfwWaitEventsTimeout(wait_s);
      glfwPollEvents();
      active = input.pending() > 0 || app.timeline.playing || app.drag.kind != DragState::Kind::kNone || AnyInputHeld();
      const double now = NowSeconds();
      const double dt = now - last;
      last = now;
      app.now_s = now;
      app.frame_ms = dt * 1000.0;
      app.ui_fps = app.ui_fps == 0 ? 1.0 / std::max(dt, 1e-6) : 0.9 * app.ui_fps + 0.1 / std::max(dt, 1e-6);
      if (frame_times.is_open() && frame_number > 0) frame_times << dt * 1000.0 << "\n";

      PollOutsideChanges(app);
      AdvancePlayback(app, dt);
      app.HandleFinishedTasks();
      if (script) {
        const bool jobs_busy = app.tasks.Busy() || app.registration_running;
        for (const InputEvent& e : script->Next(input.pending() == 0, jobs_busy)) input.Inject(e);
        if (script->done()) {
          // Where the image lay (window pixels) and what the timeline drew: what script authors aim clicks at.
          const LayoutRect& im = app.layout_report.image;
          Log().info("input script played ({} frames); image at ({:.1f}, {:.1f})-({:.1f}, {:.1f}), zoom {:.4f}; "
                     "timeline {} shapes",
                     frame_number, im.x0, im.y0, im.x1, im.y1, app.view.zoom, app.layout_report.timeline_draw_calls);
          bool stale = false;
          if (const ContourErrorFigures* f = ContourErrorsAtWorkingPose(app, &stale))
            Log().info("contour error at the working pose of frame {}: {:.3f} px / {:.3f} mm mean, Hausdorff {:.3f} px "
                       "over {} of {} contours", app.session->frame(), f->mean_px, f->mean_mm, f->hausdorff_px,
                       f->measured, f->rows.size());
          app.quit_requested = true;  // this frame is still drawn (and saved as the screenshot)
        }
      }
      PumpDecoder(app);
      PumpLearnedPreview(app);
      input.DeliverFrame();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      input.ApplyMouse();
      ImGui::NewFrame();
      DrawWorkstationFrame(app);
      ImGui::Render();

      int fb_w = 0, fb_h = 0;
      glfwGetFramebufferSize(window, &fb_w, &fb_h);
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glViewport(0, 0, fb_w, fb_h);
      glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      ++frame_number;
      const bool last_frame = options.max_frames > 0 && frame_number >= options.max_frames;
      if (!options.screenshot_path.empty() && (last_frame || glfwWindowShouldClose(window) || app.quit_requested)) {
        SaveScreenshot(options.screenshot_path, fb_w, fb_h);
        SaveScreenshotInfo(app, options.screenshot_path);
      }
      glfwSwapBuffers(window);
      if (last_frame) break;
    }
    Log().debug("workstation closed after {} frames", frame_number);
    SaveUiStateOnExit(app);
    if (Status saved = SaveLayoutSettings(app.layout); !saved.ok()) Log().warn("{}", saved.message());
    app.tasks.CancelAll();
    app.tasks.JoinAll();
    if (app.frame_texture) glDeleteTextures(1, &app.frame_texture);
    app.fetcher.reset();
  }
  input.Uninstall();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace twinlabel::ui
