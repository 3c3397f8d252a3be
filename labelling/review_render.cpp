#include "labelling/review_render.h"

#include <cstdio>
#include <map>

#include "assets/image_standardisation.h"
#include "assets/video_writer.h"
#include "labelling/see_through_overlay.h"
#include "labelling/sequence_context.h"

namespace twinlabel {

StatusOr<ReviewRenderResult> RenderReviewVideo(const ProjectStore& store, const SequenceRecord& sequence,
                                               const ReviewRenderOptions& options, Job& job) {
  if (!options.Check()) return Status::Error("render options: need --out and a valid frame range");
  auto ctx = LoadSequenceContext(store, sequence, true);
  if (!ctx.ok()) return ctx.status();
  const int64_t n = ctx->video->info().frame_count;
  const int64_t last = options.last < 0 ? n - 1 : std::min(options.last, n - 1);
  if (options.first > last) return Status::Error("frame range is outside the video (" + std::to_string(n) + " frames)");

  RasterOptions raster;
  for (const std::string& name : options.structures) {
    const int i = ctx->twin.FindName(name);
    if (i < 0) return Status::Error("the twin has no structure '" + name + "'");
    raster.structures.push_back(i);
  }
  StatusOr<PatientTwin> display = TwinWithOpacities(ctx->twin, options.opacity);
  if (!display.ok()) return display.status();
  const std::vector<int> order = SeeThroughOrder(*display, raster.structures);
  auto contours = store.ListObservedContours(sequence.id, options.first, last);
  if (!contours.ok()) return contours.status();
  std::map<int64_t, std::vector<ObservedContour>> contours_by_frame;
  if (options.observed_contours)
    for (ObservedContour& c : *contours) contours_by_frame[c.frame].push_back(std::move(c));
  auto keyframes = store.ListKeyframes(sequence.id);
  if (!keyframes.ok()) return keyframes.status();
  auto poses = store.ReadFramePoses(sequence.id, options.first, last);
  if (!poses.ok()) return poses.status();
  auto anomalies = store.ListAnomalies(sequence.id);
  if (!anomalies.ok()) return anomalies.status();
  struct Shown {
    Rigid3 pose;
    std::string source;
    PoseQuality quality;
  };
  std::map<int64_t, Shown> shown;
  for (const FramePose& p : *poses) shown[p.frame] = {p.cam_from_twin, PoseSourceName(p.source), p.quality};
  for (const KeyframeRecord& k : *keyframes) shown[k.frame] = {k.cam_from_twin, "keyframe", {}};

  auto undistorter = FrameStandardiser::CreateUndistorter(ctx->camera);
  if (!undistorter.ok()) return undistorter.status();
  const CameraModel pinhole = ctx->camera.WithoutDistortion();
  VideoWriterOptions vopt;
  vopt.fps = sequence.fps > 0 ? sequence.fps : 30.0;
  vopt.crf = options.crf;
  const int out_w = pinhole.width & ~1, out_h = pinhole.height & ~1;  // yuv420p needs even sizes
  auto writer = VideoWriter::Open(options.out_path, out_w, out_h, vopt);
  if (!writer.ok()) return writer.status();

  ReviewRenderResult result;
  job.SetTotal(last - options.first + 1);
  RasterImage image;
  for (int64_t f = options.first; f <= last; ++f) {
    if (job.IsCancelRequested()) return Status::Error("render cancelled");
    auto frame = ctx->video->Frame(f);
    if (!frame.ok()) return frame.status().WithContext("frame " + std::to_string(f));
    auto undistorted = undistorter->Apply(*frame);
    if (!undistorted.ok()) return undistorted.status();
    cv::Mat bgr = *undistorted;
    std::vector<std::string> lines = {sequence.name + "  frame " + std::to_string(f) + " / " + std::to_string(n - 1)};
    const auto it = shown.find(f);
    if (it != shown.end()) {
      if (options.see_through) {
        CompositeSeeThrough(pinhole, it->second.pose, *display, order, options.style, &image, bgr);
      } else {
        RasterizeInto(pinhole, it->second.pose, *display, raster, &image);
        CompositeOverlay(image, *display, options.style, bgr);
      }
      std::string line = it->second.source;
      const PoseQuality& q = it->second.quality;
      char buf[96];
      if (q.inliers >= 0) {
        std::snprintf(buf, sizeof buf, "  inliers %lld", static_cast<long long>(q.inliers));
        line += buf;
      }
      if (std::isfinite(q.reprojection_px)) {
        std::snprintf(buf, sizeof buf, "  reproj %.2f px", q.reprojection_px);
        line += buf;
      }
      lines.push_back(line);
      ++result.frames_with_pose;
    } else {
      lines.push_back("no pose");
    }
    if (auto c = contours_by_frame.find(f); c != contours_by_frame.end())
      DrawObservedContours(c->second, ctx->camera, *display, bgr);
    if (options.legend) DrawLegend(*display, order, bgr);
    std::string banner;
    for (const AnomalyRecord& a : *anomalies)
      if (a.review == ReviewState::kOpen && f >= a.first && f <= a.last) banner += (banner.empty() ? "FLAG: " : ", ") + a.type;
    if (!banner.empty()) ++result.frames_flagged;
    DrawCaption(bgr, lines, banner);
    if (Status s = (*writer)->Write(bgr(cv::Rect(0, 0, out_w, out_h)).clone()); !s.ok()) return s;
    ++result.frames;
    job.Advance();
  }
  if (Status s = (*writer)->Close(); !s.ok()) return s;
  return result;
}

}  // namespace twinlabel
