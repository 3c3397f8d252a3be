#include "session/registration_preview.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "assets/stereo_frames.h"
#include "tracking/contour_snap.h"
#include "tracking/stereo_registration.h"
#include "tracking/twin_cloud_registration.h"

namespace twinlabel {
namespace {

std::string Format(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

void ContourSnapRun(const RegistrationInputs& in, RegistrationOutcome* out) {
  auto image = in.video->Frame(in.frame);
  if (!image.ok()) {
    out->status = image.status();
    return;
  }
  auto r = SnapContour(*image, in.camera, *in.twin, in.start);
  if (!r.ok()) {
    out->status = r.status().WithContext("contour snap");
    return;
  }
  out->cam_from_twin = r->cam_from_twin;
  out->provenance = PoseSource::kManual;  // a refinement of the expert's alignment (the Snap of manual alignment)
  out->owner = "contour snap";
  out->figures = Format("edge RMS %.2f -> %.2f px, %.0f rounds", r->rms_before_px, r->rms_px, r->rounds) +
                 Format(", %.0f of %.0f points matched", r->matched, r->sampled) + (r->converged ? "" : ", not converged") +
                 Format("\nrotation +-%.1f deg about its least constrained axis (from the edges)",
                        r->weakest_rotation_sigma_deg);
  out->doubt = RegistrationDoubt(r->converged, r->matched, r->sampled);
}

// Contour-guided alignment to the frame's observed contours, the code of `twinlabel register contours`.
void ObservedContoursRun(const RegistrationInputs& in, RegistrationOutcome* out) {
  ContourRegistrationOptions options;
  options.edge_weight = in.contour_edge_weight;
  cv::Mat image;
  if (options.edge_weight > 0) {
    auto frame = in.video->Frame(in.frame);
    if (!frame.ok()) {
      out->status = frame.status();
      return;
    }
    image = *frame;
  }
  auto r = options.edge_weight > 0 ? RegisterToContours(in.camera, *in.twin, in.start, in.contours, options, image)
                                   : RegisterToContours(in.camera, *in.twin, in.start, in.contours, options);
  if (!r.ok()) {
    out->status = r.status().WithContext("register to contours");
    return;
  }
  out->cam_from_twin = r->cam_from_twin;
  out->provenance = PoseSource::kManual;  // as `register contours --write`: the expert's contours guide it
  out->owner = "register to contours";
  out->figures = Format("contour error %.2f -> %.2f px over %.0f contours", r->mean_px_before, r->mean_px,
                        static_cast<double>(in.contours.size())) +
                 Format(", %.0f rounds, %.0f rim points", r->rounds, r->points) + (r->converged ? "" : ", not converged");
  if (options.edge_weight > 0)
    out->figures += Format("\nedges (weight %.1f): %.0f of %.0f silhouette points matched, RMS %.2f px",
                           options.edge_weight, r->edge_matched, r->edge_sampled, r->edge_rms_px);
  out->doubt = RegistrationDoubt(r->converged, 0, 0);
  if (r->mean_px > r->mean_px_before)
    out->doubt += (out->doubt.empty() ? "" : ", ") + std::string("the contour error grew");
}

void StereoCloudRun(const RegistrationInputs& in, RegistrationOutcome* out) {
  const SequenceStereo& st = *in.stereo;
  auto frames = StereoFrames::Open(st.left_video, st.right_video, StereoFramesOptions());
  if (!frames.ok()) {
    out->status = frames.status().WithContext("stereo view");
    return;
  }
  auto pair = (*frames)->Frame(in.frame);
  if (!pair.ok()) {
    out->status = pair.status().WithContext("stereo frame " + std::to_string(in.frame));
    return;
  }
  StereoRegistrationOptions o;
  int mask_pixels = 0;
  auto cloud = ComputeTwinStereoCloud(pair->left, pair->right, st.stereo, *in.twin, in.start, in.roi, o, nullptr,
                                      &mask_pixels);
  if (!cloud.ok()) {
    out->status = cloud.status().WithContext("stereo cloud");
    return;
  }
  auto fc = std::make_shared<FrameCloud>();
  fc->sequence_id = in.sequence_id;
  fc->frame = in.frame;
  fc->points = std::move(cloud->points);
  fc->valid_disparities = cloud->valid_disparities;
  fc->removed_outliers = cloud->removed_outliers;
  fc->mask_pixels = mask_pixels;
  fc->in_drawn_region = !in.roi.empty();
  fc->baseline_mm = cloud->baseline_mm;
  fc->ms = cloud->time_ms;
  std::vector<double> z;
  z.reserve(fc->points.size());
  for (const auto& p : fc->points) z.push_back(p.z());
  std::sort(z.begin(), z.end());
  if (!z.empty()) {
    fc->depth_min = z.front();
    fc->depth_median = z[z.size() / 2];
    fc->depth_max = z.back();
  }
  out->figures = Format("%.0f points, depth %.0f-%.0f mm (median %.0f)", static_cast<double>(fc->points.size()),
                        fc->depth_min, fc->depth_max, fc->depth_median) +
                 Format(", baseline %.1f mm, %.0f outliers removed", fc->baseline_mm, fc->removed_outliers);
  out->cloud = std::move(fc);
}

void CloudIcpRun(const RegistrationInputs& in, RegistrationOutcome* out) {
  auto r = RegisterCloudToTwin(in.cloud->points, *in.twin, in.start, StereoRegistrationOptions());
  if (!r.ok()) {
    out->status = r.status().WithContext("ICP to the stereo cloud");
    return;
  }
  out->cam_from_twin = r->cam_from_twin;
  out->provenance = PoseSource::kRegisteredIcp;
  out->owner = "stereo ICP";
  out->figures = Format("rmse %.2f -> %.2f mm, fitness %.2f -> %.2f", r->rmse_before, r->icp.rmse, r->fitness_before,
                        r->icp.fitness) +
                 "\n" + std::to_string(r->icp.iterations) + " iterations" + (r->icp.converged ? "" : " (cap)") +
                 Format(", %.0f points (voxel %.1f mm)", r->icp_points, r->icp_voxel_mm);
  // ICP's fitness is the fraction of the cloud's points it matched.
  out->doubt = RegistrationDoubt(r->icp.converged, r->icp.fitness, 1.0);
}

void GlobalRun(const RegistrationInputs& in, RegistrationOutcome* out) {
  // The twin onto the cloud's largest connected surface, each hypothesis judged on the side of the twin the camera
  // sees (tracking/twin_cloud_registration.h); a doubtful answer is still shown, labelled as such.
  auto r = RegisterTwinToCloudGlobal(in.cloud->points, *in.twin, TwinCloudGlobalOptions());
  if (!r.ok()) {
    out->status = r.status().WithContext("global registration");
    return;
  }
  const TwinCloudGlobalOptions defaults;
  out->cam_from_twin = r->cam_from_twin;  // twin -> camera-frame cloud
  out->provenance = PoseSource::kRegisteredIcp;  // FPFH + RANSAC, refined by point-to-plane ICP
  out->owner = r->trusted ? "global" : "global (NOT trusted)";
  if (!r->trusted)
    out->doubt = "not trusted: too little of the cloud on the twin's visible side, or too close a runner-up";
  out->figures = (r->trusted ? std::string()
                             : Format("NOT trusted (needs %.0f %% on the visible side and %.0f points more than the "
                                      "next hypothesis)\n",
                                      100 * defaults.min_visible_fitness, 100 * defaults.min_margin)) +
                 Format("%.0f %% of the cloud on the twin's visible side (rmse %.2f mm), next hypothesis %.0f %%",
                        100 * r->visible_fitness, r->rmse, 100 * r->runner_up_fitness) +
                 "\n" +
                 Format("%.0f of %.0f cloud voxels in its largest surface, search voxel %.1f mm, ",
                        static_cast<double>(r->cloud_voxels_kept), static_cast<double>(r->cloud_voxels), r->voxel_mm) +
                 std::to_string(r->global.ransac_iterations) + " RANSAC draws, " +
                 std::to_string(r->hypotheses_judged) + " hypotheses judged" + Format(", %.0f ms", r->time_ms);
}

}  // namespace

std::string RegistrationDoubt(bool converged, double matched, double sampled) {
  std::string doubt;
  if (!converged) doubt = "did not converge";
  if (sampled > 0 && matched < 0.5 * sampled) {
    const std::string part = sampled == 1.0 ? Format("matched only %.0f %% of its points", 100 * matched)
                                            : Format("matched only %.0f of %.0f points", matched, sampled);
    doubt += (doubt.empty() ? "" : ", ") + part + " (under half)";
  }
  return doubt;
}

const char* RegistrationKindName(RegistrationKind kind) {
  switch (kind) {
    case RegistrationKind::kContourSnap: return "contour snap";
    case RegistrationKind::kStereoCloud: return "stereo cloud";
    case RegistrationKind::kCloudIcp: return "cloud ICP";
    case RegistrationKind::kGlobal: return "global";
    case RegistrationKind::kObservedContours: return "register to contours";
  }
  return "registration";
}

RegistrationInputs MakeRegistrationInputs(const Session& s, RegistrationKind kind,
                                          const std::optional<SequenceStereo>& stereo,
                                          std::shared_ptr<const FrameCloud> cloud) {
  RegistrationInputs in;
  in.kind = kind;
  in.sequence_id = s.sequence().id;
  in.frame = s.frame();
  if (s.has_pose()) in.start = s.pose();
  in.video = s.video();
  in.camera = s.camera();
  if (s.twin()) in.twin = std::make_shared<const PatientTwin>(*s.twin());
  in.stereo = stereo;
  in.cloud = std::move(cloud);
  for (const ObservedContour& c : s.FrameContours(s.frame())) in.contours.push_back({c.structure, c.points_px, c.closed});
  return in;
}

std::string RegistrationRefusal(const RegistrationInputs& in) {
  if (!in.twin || in.twin->structures.empty()) return "the sequence has no twin";
  if (in.frame < 0) return "no frame";
  switch (in.kind) {
    case RegistrationKind::kContourSnap:
      if (!in.video) return "the sequence's video is missing";
      if (in.camera.width <= 0) return "the sequence has no calibration";
      return "";
    case RegistrationKind::kStereoCloud:
      if (!in.stereo)
        return "the sequence has no right view: attach one with `twinlabel new ... --right-video R "
               "[--stereo-calib S]`";
      return "";
    case RegistrationKind::kCloudIcp:
    case RegistrationKind::kGlobal:
      if (!in.cloud) return "no stereo cloud yet: reconstruct one first (Stereo cloud)";
      if (in.cloud->sequence_id != in.sequence_id || in.cloud->frame != in.frame)
        return "the stereo cloud is of frame " + std::to_string(in.cloud->frame) + ": reconstruct this frame's";
      return "";
    case RegistrationKind::kObservedContours:
      if (in.camera.width <= 0) return "the sequence has no calibration";
      if (in.contour_edge_weight > 0 && !in.video) return "the edge term needs the sequence's video";
      if (in.contours.empty()) return "the frame has no observed contour: draw one in Align > Contours (C)";
      return "";
  }
  return "";
}

RegistrationOutcome RunRegistration(const RegistrationInputs& in) {
  const auto start = std::chrono::steady_clock::now();
  RegistrationOutcome out;
  out.kind = in.kind;
  out.sequence_id = in.sequence_id;
  out.frame = in.frame;
  out.start = in.start;
  if (std::string why = RegistrationRefusal(in); !why.empty()) {
    out.status = Status::Error(why);
    return out;
  }
  try {
    switch (in.kind) {
      case RegistrationKind::kContourSnap: ContourSnapRun(in, &out); break;
      case RegistrationKind::kStereoCloud: StereoCloudRun(in, &out); break;
      case RegistrationKind::kCloudIcp: CloudIcpRun(in, &out); break;
      case RegistrationKind::kGlobal: GlobalRun(in, &out); break;
      case RegistrationKind::kObservedContours: ObservedContoursRun(in, &out); break;
    }
  } catch (const std::exception& e) {
    out.status = Status::Error(std::string(RegistrationKindName(in.kind)) + " failed: " + e.what());
    out.cam_from_twin.reset();
  }
  out.ms = Ms(start);
  return out;
}

RegistrationTask StartRegistration(TaskManager& tasks, RegistrationInputs in) {
  RegistrationTask task;
  task.outcome = std::make_shared<std::optional<RegistrationOutcome>>();
  const std::string name = std::string("register: ") + RegistrationKindName(in.kind);
  task.handle = tasks.Launch(name, [in = std::move(in), outcome = task.outcome](Job& job) -> Status {
    job.SetStatusText("frame " + std::to_string(in.frame));
    *outcome = RunRegistration(in);  // never throws; its failure is the outcome's status, shown by the panel
    return job.IsCancelRequested() ? CancelledStatus() : Status::Ok();
  });
  return task;
}

}  // namespace twinlabel
