#pragma once
// State shared by the workstation's panels for one window: the open session, view and timeline settings, the GL
// textures of the current frame and overlay, messages and background jobs. Lives on the UI thread only.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <thread>
#include <string>
#include <vector>

#include "core/job.h"
#include "ui/contour_drawing.h"
#include "ui/contour_error_view.h"
#include "ui/frame_fetcher.h"
#include "ui/held_key_stepper.h"
#include "ui/landmark_registration_view.h"
#include "ui/layout.h"
#include "ui/pose_preview.h"
#include "ui/roi_drawing.h"
#include "ui/session.h"
#include "ui/twin_renderer.h"

namespace twinlabel::ui {

struct ViewState {
  float zoom = 1.0f;            // screen pixels per image pixel
  float pan_x = 0, pan_y = 0;   // screen offset of the image's top-left corner from the canvas corner
  bool fit_pending = true;      // fit the image into the canvas at the next draw
  bool auto_fit = false;        // the view is the fitted one: refit when the canvas changes size (a proposal bar
                                // appears, the window or a splitter moves); cleared by zooming or panning by hand
  bool undistort = true;        // show the undistorted frame (the overlay is the pinhole image of K)
  bool show_overlay = true;
  float overlay_opacity = 0.65f;
  RenderMode mode = RenderMode::kSeeThrough;  // internal structures through the parenchyma, as `render` draws
  int contour_px = 2;
  bool show_labels = false;   // structure names at their projected centroids
  bool crop_to_twin = false;  // keep the view on the twin's projected region (refitted when the frame changes)
  int64_t cropped_frame = -1;  // the frame the crop was last fitted for
  // Canvas geometry of the last draw (screen pixels), for shortcuts that act on the view.
  float canvas_x = 0, canvas_y = 0, canvas_w = 0, canvas_h = 0;
};

struct TimelineState {
  int64_t view_first = 0;   // visible frame range (zoom)
  int64_t view_last = -1;   // -1 = whole sequence
  bool playing = false;
  double play_clock_s = 0;  // time accumulated since the last frame advance
};

// Manual alignment gesture in progress in the viewport.
struct DragState {
  enum class Kind { kNone, kRotate, kRoll, kTranslate, kPan, kWheel } kind = Kind::kNone;
  float start_x = 0, start_y = 0;  // screen
  Rigid3 start_pose;
  // Rotate: about the twin point under the press (else the centroid); roll: about the ray through the centroid.
  // Speed from the twin's size on screen at the press (ui/twin_view.h: a drag across it turns ~180 degrees).
  double radians_per_px = 0;
  Eigen::Vector3d grabbed_in_twin = Eigen::Vector3d::Zero();
  Eigen::Vector2d grabbed_px = Eigen::Vector2d::Zero();
  double last_wheel_s = 0;
};

// A series drawn under the pose plots besides the poses themselves (e.g. a registration's error against the
// labels), for one sequence; points are (frame, value), in frame order. color: ImU32 (IM_COL32).
struct ExtraPlotSeries {
  std::string name;
  std::string owner;  // who made it ("learned"), to replace or clear its own
  uint32_t color = 0xffffffff;
  int64_t sequence_id = 0;
  std::vector<std::pair<int64_t, double>> points;
};

struct LearnedState;  // ui/learned_preview.h

struct AppState;
struct BackgroundJob {
  std::shared_ptr<Job> job;
  std::shared_ptr<std::thread> thread;
  // Run once on the UI thread after the job finished (e.g. re-read the poses a track job wrote).
  std::function<void(AppState&)> on_finished;
  bool finish_handled = false;
};

struct AppState {
  std::string project_path;
  std::unique_ptr<Session> session;
  std::string open_error;

  ViewState view;
  TimelineState timeline;
  // Left / right arrow stepping while held (rate and delay from WorkstationOptions::stepping).
  HeldKeyStepper step_forward, step_back;
  DragState drag;
  LandmarkState landmarks;
  std::vector<StructureStyle> styles;  // mirrors the twin's structures

  // Current frame texture and decoder.
  std::unique_ptr<FrameFetcher> fetcher;
  std::shared_ptr<std::atomic<bool>> undistort_flag = std::make_shared<std::atomic<bool>>(true);
  int64_t requested_frame = -1;
  int64_t shown_frame = -1;
  std::string frame_error;
  unsigned int frame_texture = 0;
  int frame_tex_w = 0, frame_tex_h = 0;
  double last_decode_ms = 0;
  // Scrub proxy (assets/video_proxy.h): a small all-intra copy of the video, shown while the timeline is dragged.
  std::shared_ptr<VideoSource> proxy;
  std::unique_ptr<FrameFetcher> proxy_fetcher;
  int64_t proxy_requested = -1;
  bool scrubbing = false;      // the scrubber is held this frame
  bool showing_proxy = false;  // the frame texture holds a proxy frame

  // A registration's proposed pose, drawn as a ghost beside the working pose (ui/pose_preview.h).
  PosePreview preview;
  // The Register tab's last stereo cloud (ui/registration_preview.h), for picking 3D-3D landmarks on it.
  std::shared_ptr<const FrameCloud> stereo_cloud;
  // A polygon drawn on the frame for the stereo cloud (ui/roi_drawing.h); while drawing, viewport clicks add vertices.
  RoiState roi;
  // Observed contours (Align > Contours): the one being drawn, the selection, a vertex drag (ui/contour_drawing.h);
  // the ImGui frame on which the Contours tab was last drawn (the viewport edits contours only while it shows);
  // the contour error at the working pose and at the preview's pose (ui/contour_error_view.h).
  ContourDrawState contour_draw;
  int contour_panel_frame = -1;
  ContourErrorCache contour_error_working, contour_error_preview;
  std::vector<ExtraPlotSeries> extra_plots;
  std::shared_ptr<LearnedState> learned;  // the Learned tab (ui/learned_preview.h)

  std::unique_ptr<TwinRenderer> renderer;
  bool overlay_dirty = true;
  bool force_overlay_render = false;  // benchmarks: render the twin every frame
  bool force_coarse_overlay = false;  // benchmarks: always the coarse level of detail (as while dragging)

  // Layout (sections, tabs, splitters; kept between runs) and what the last frame measured of it.
  LayoutState layout;
  LayoutReport layout_report;
  bool show_help = false;
  bool show_guide = false;   // Help > Workflow guide
  bool show_about = false;   // Help > About
  bool show_legend = false;  // Help > Legend (timeline colours)
  bool show_goto = false;    // Ctrl+G: go to a frame or time
  bool show_project_browser = false;

  // Messages: a short-lived flash line and a log of errors.
  std::string flash;
  double flash_until_s = 0;
  std::deque<std::string> log;
  double now_s = 0;
  double last_outside_check_s = 0;  // when the project was last checked for another process's commits
  double ui_fps = 0;
  double frame_ms = 0;

  std::shared_ptr<void> film_strip;  // film_strip_panel.cpp's state (textures, thumbnail decoder)
  std::vector<BackgroundJob> jobs;
  bool registration_running = false;  // the Register tab's worker is busy (a script's `wait jobs` waits for it)
  std::string author;
  bool quit_requested = false;
  bool history_scroll_pending = true;  // the History tab scrolls to the current step after a jump

  void Flash(const std::string& text, double seconds = 2.5) {
    flash = text;
    flash_until_s = now_s + seconds;
  }
  // Shows a failure (flash line and log); returns whether the status was ok.
  bool Report(const Status& status) {
    if (status.ok()) return true;
    Flash(status.message(), 5.0);
    log.push_back(status.message());
    while (log.size() > 200) log.pop_front();
    return false;
  }
};

}  // namespace twinlabel::ui
