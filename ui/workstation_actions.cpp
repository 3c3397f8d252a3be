// Actions shared by several panels: open a project, react to a changed session, move to a frame.
#include <algorithm>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ui/background_jobs.h"
#include "ui/panels.h"
#include "ui/recent_projects.h"

namespace twinlabel::ui {

std::string FormatTime(double seconds) {
  if (!(seconds >= 0)) seconds = 0;
  const int minutes = static_cast<int>(seconds / 60);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%d:%06.3f", minutes, seconds - 60.0 * minutes);
  return buf;
}

std::string FormatFrameOf(int64_t frame, int64_t frame_count) {
  return std::to_string(frame) + " / " + std::to_string(std::max<int64_t>(frame_count - 1, 0));
}

void GoToFrame(AppState& app, int64_t frame) {
  if (!app.session) return;
  if (app.session->editing()) app.Report(app.session->EndPoseEdit("align twin"));
  app.session->SetFrame(frame);
  app.overlay_dirty = true;
}

void OnSessionChanged(AppState& app) {
  app.styles.clear();
  app.fetcher.reset();
  app.proxy_fetcher.reset();
  app.proxy.reset();
  app.showing_proxy = false;
  app.requested_frame = -1;
  app.shown_frame = -1;
  app.overlay_dirty = true;
  ClearPosePreview(app.preview);  // it belonged to the previous session's frames
  if (!app.session) return;
  if (const PatientTwin* twin = app.session->twin()) {
    for (const TwinStructure& s : twin->structures) app.styles.push_back({s.color, s.opacity, s.visible});
    app.renderer->SetTwin(*twin);
  } else {
    app.renderer->SetTwin(PatientTwin());
  }
  std::shared_ptr<VideoSource> video = app.session->video();
  if (!video) return;
  // Undistortion maps for the K of the sequence (identity when there is no distortion).
  auto maps = std::make_shared<std::pair<cv::Mat, cv::Mat>>();
  const CameraModel& cam = app.session->camera();
  if (cam.HasDistortion() && cam.width == video->info().width && cam.height == video->info().height) {
    cv::Mat K(3, 3, CV_64F), dist(1, cam.num_dist, CV_64F);
    const Eigen::Matrix3d k = cam.K();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = k(r, c);
    for (int i = 0; i < cam.num_dist; ++i) dist.at<double>(0, i) = cam.dist[i];
    cv::initUndistortRectifyMap(K, dist, cv::Mat(), K, cv::Size(cam.width, cam.height), CV_32FC2, maps->first,
                                maps->second);
  }
  std::shared_ptr<std::atomic<bool>> undistort = app.undistort_flag;
  app.fetcher = std::make_unique<FrameFetcher>([video, maps, undistort](int64_t index) -> StatusOr<cv::Mat> {
    StatusOr<cv::Mat> frame = video->Frame(index);
    if (!frame.ok() || maps->first.empty() || !undistort->load()) return frame;
    cv::Mat out;
    cv::remap(*frame, out, maps->first, maps->second, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    return out;
  });
  OpenScrubProxy(app);
}

void OpenProject(AppState& app, const std::string& path) {
  auto session = Session::Open(path);
  if (!session.ok()) {
    app.open_error = session.status().message();
    app.Report(session.status().WithContext("cannot open " + path));
    app.show_project_browser = true;
    return;
  }
  // The pose being dragged is stored before the project changes; a failure is shown (the drag is then lost).
  if (app.session && app.session->editing()) app.Report(app.session->EndPoseEdit("align twin"));
  app.session = std::move(session).value();
  if (!app.author.empty()) app.session->store().set_author(app.author);
  app.project_path = path;
  app.open_error.clear();
  app.landmarks = LandmarkState();
  app.stereo_cloud.reset();  // of the previous project (sequence ids and frames repeat between projects)
  app.roi = RoiState();
  app.timeline = TimelineState();
  app.view.fit_pending = true;
  if (auto zoom = app.session->UiState("zoom")) {
    float z = 0, px = 0, py = 0;
    if (std::sscanf(zoom->c_str(), "%f", &z) == 1 && z > 0.01f) {
      app.view.zoom = z;
      if (auto pan = app.session->UiState("pan"); pan && std::sscanf(pan->c_str(), "%f %f", &px, &py) == 2) {
        app.view.pan_x = px;
        app.view.pan_y = py;
        app.view.fit_pending = false;
        app.view.auto_fit = false;
      }
    }
  }
  AddRecentProject(path);
  OnSessionChanged(app);
  for (const LoadProblem& p : app.session->problems()) app.log.push_back(p.message);
  app.Flash(app.session->problems().empty() ? "opened " + path : "opened with problems: see the Project tab");
}

}  // namespace twinlabel::ui
