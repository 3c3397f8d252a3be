#pragma once
// State shared by the workstation's panels for one window: the headless workspace (session/workspace.h: the open
// session, pose preview, plot series, background tasks, messages), view and timeline settings and the GL textures
// of the current frame and overlay. Lives on the UI thread only.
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
#include "session/contour_drawing.h"
#include "session/contour_error_view.h"
#include "session/frame_fetcher.h"
#include "session/landmark_registration_view.h"
#include "session/pose_preview.h"
#include "session/roi_drawing.h"
#include "session/session.h"
#include "session/workspace.h"
#include "ui/held_key_stepper.h"
#include "ui/layout.h"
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
  // Speed from the twin's size on screen at the press (session/twin_view.h: a drag across it turns ~180 degrees).
  double radians_per_px = 0;
  Eigen::Vector3d grabbed_in_twin = Eigen::Vector3d::Zero();
  Eigen::Vector2d grabbed_px = Eigen::Vector2d::Zero();
  double last_wheel_s = 0;
};

// The window's state: the headless workspace (session, preview, plots, tasks, messages) and what is drawn.
struct AppState : Workspace {
  std::string project_path;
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

  // The Register tab's last stereo cloud (session/registration_preview.h), for picking 3D-3D landmarks on it.
  std::shared_ptr<const FrameCloud> stereo_cloud;
  // A polygon drawn on the frame for the stereo cloud (session/roi_drawing.h); while drawing, viewport clicks add vertices.
  RoiState roi;
  // Observed contours (Align > Contours): the one being drawn, the selection, a vertex drag (session/contour_drawing.h);
  // the ImGui frame on which the Contours tab was last drawn (the viewport edits contours only while it shows);
  // the contour error at the working pose and at the preview's pose (session/contour_error_view.h).
  ContourDrawState contour_draw;
  int contour_panel_frame = -1;
  ContourErrorCache contour_error_working, contour_error_preview;

  std::unique_ptr<TwinRenderer> renderer;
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

  double last_outside_check_s = 0;  // when the project was last checked for another process's commits
  double ui_fps = 0;
  double frame_ms = 0;

  std::shared_ptr<void> film_strip;  // film_strip_panel.cpp's state (textures, thumbnail decoder)
  bool registration_running = false;  // the Register tab's worker is busy (a script's `wait jobs` waits for it)
  std::string author;
  bool quit_requested = false;
  bool history_scroll_pending = true;  // the History tab scrolls to the current step after a jump
};

}  // namespace twinlabel::ui
