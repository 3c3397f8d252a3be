#include "session/landmark_registration_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "labelling/sequence_stereo.h"
#include "session/registration_preview.h"
#include "tracking/landmark_registration.h"
#include "tracking/registration_metrics.h"

namespace twinlabel {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Projects(const Eigen::Vector3d& p_in_cam) { return p_in_cam.allFinite() && p_in_cam.z() > 1e-6; }

Eigen::Vector2d Pinhole(const Eigen::Matrix3d& K, const Eigen::Vector3d& p_in_cam) {
  return {K(0, 0) * p_in_cam.x() / p_in_cam.z() + K(0, 2), K(1, 1) * p_in_cam.y() / p_in_cam.z() + K(1, 2)};
}

// Mean vertex error over the parenchyma, else over every structure's vertices.
double VertexError(const PatientTwin& twin, const Rigid3& a, const Rigid3& b) {
  const int parenchyma = twin.FindRole(StructureRole::kParenchyma);
  if (parenchyma >= 0 && !twin.structures[static_cast<size_t>(parenchyma)].mesh.positions.empty())
    return MeanVertexError(twin.structures[static_cast<size_t>(parenchyma)].mesh, a, b);
  TriangleMesh all;
  for (const TwinStructure& st : twin.structures)
    all.positions.insert(all.positions.end(), st.mesh.positions.begin(), st.mesh.positions.end());
  return all.positions.empty() ? 0.0 : MeanVertexError(all, a, b);
}

void CompareWithLabel(LandmarkSolution& sol, const PatientTwin& twin, const Eigen::Matrix3d& K) {
  sol.targets.clear();
  sol.tre_mean_mm = sol.tre_max_mm = 0;
  sol.target_reprojection_mean_px = sol.target_reprojection_max_px = 0;
  sol.mesh_vertex_error_mm = 0;
  if (!sol.label) return;
  sol.targets = LandmarkTargets(twin);
  std::vector<Eigen::Vector3d> points;
  for (const LandmarkTargetError& t : sol.targets) points.push_back(t.point_in_twin);
  const PointErrors tre = TargetRegistrationError(points, sol.cam_from_twin, *sol.label);
  sol.tre_mean_mm = tre.mean;
  sol.tre_max_mm = tre.max;
  std::vector<double> reprojection;
  for (size_t i = 0; i < sol.targets.size(); ++i) {
    LandmarkTargetError& t = sol.targets[i];
    t.tre_mm = tre.per_point[i];
    const Eigen::Vector3d a = sol.cam_from_twin * t.point_in_twin, b = *sol.label * t.point_in_twin;
    t.reprojection_px = Projects(a) && Projects(b) ? (Pinhole(K, a) - Pinhole(K, b)).norm() : kNaN;
    if (std::isfinite(t.reprojection_px)) reprojection.push_back(t.reprojection_px);
  }
  const PointErrors rep = SummariseErrors(reprojection);
  sol.target_reprojection_mean_px = rep.mean;
  sol.target_reprojection_max_px = rep.max;
  sol.mesh_vertex_error_mm = VertexError(twin, sol.cam_from_twin, *sol.label);
}

std::string Figures(const LandmarkSolution& sol) {
  char line[256];
  const char* unit = LandmarkResidualUnit(sol.mode);
  int n = std::snprintf(line, sizeof(line), "%s, %d pairs: %s %.2f %s (max %.2f)", LandmarkModeName(sol.mode),
                        sol.pairs, sol.mode == LandmarkMode::kPoint ? "FRE" : "RMS", sol.rms, unit, sol.max_residual);
  if (sol.label && n > 0 && n < static_cast<int>(sizeof(line)))
    std::snprintf(line + n, sizeof(line) - static_cast<size_t>(n),
                  "; vs %s label: TRE %.1f mm (max %.1f), targets %.1f px, vertices %.1f mm", sol.label_source.c_str(),
                  sol.tre_mean_mm, sol.tre_max_mm, sol.target_reprojection_mean_px, sol.mesh_vertex_error_mm);
  return line;
}

}  // namespace

const char* LandmarkModeName(LandmarkMode mode) {
  return mode == LandmarkMode::kPoint ? "3D-3D (Kabsch)" : "2D-3D (PnP)";
}

size_t MinLandmarkPairs(LandmarkMode mode) { return mode == LandmarkMode::kPoint ? 3 : 4; }

const char* LandmarkResidualUnit(LandmarkMode mode) { return mode == LandmarkMode::kPoint ? "mm" : "px"; }

double LandmarkResidualScale(LandmarkMode mode) { return mode == LandmarkMode::kPoint ? 4.0 : 8.0; }

std::vector<LandmarkTargetError> LandmarkTargets(const PatientTwin& twin) {
  std::vector<LandmarkTargetError> out;
  for (const TwinStructure& st : twin.structures) {
    if (st.mesh.positions.empty()) continue;
    LandmarkTargetError t;
    t.name = st.name.empty() ? RoleName(st.role) : st.name;
    t.point_in_twin = st.mesh.Centroid();
    out.push_back(std::move(t));
  }
  return out;
}

std::optional<Rigid3> FrameLabel(const Session& session, int64_t frame, std::string* source) {
  if (auto k = session.keyframes().find(frame); k != session.keyframes().end()) {
    if (source) *source = PoseSourceName(k->second.source);
    return k->second.cam_from_twin;
  }
  if (auto p = session.frame_poses().find(frame); p != session.frame_poses().end()) {
    if (source) *source = PoseSourceName(p->second.source);
    return p->second.cam_from_twin;
  }
  return std::nullopt;
}

void RefreshLandmarkStereo(LandmarkState& lm, Session& session) {
  const std::string key = session.store().path() + "#" + std::to_string(session.sequence().id);
  if (key == lm.stereo_key) return;
  lm.stereo_key = key;
  lm.has_stereo = false;
  auto loaded = LoadSequenceStereo(session.store(), session.sequence());
  if (!loaded.ok()) lm.stereo_why = "the right view is unusable: " + loaded.status().message();
  else if (!loaded->has_value()) lm.stereo_why = "3D-3D needs a stereo sequence: this one has no right view";
  else lm.has_stereo = true;
  if (lm.has_stereo) lm.stereo_why.clear();
  if (!lm.has_stereo && lm.mode == LandmarkMode::kPoint) {
    ClearLandmarkPairs(lm);
    lm.mode = LandmarkMode::kPixel;
  }
}

Status SetLandmarkMode(LandmarkState& lm, LandmarkMode mode) {
  if (mode == lm.mode) return Status::Ok();
  if (mode == LandmarkMode::kPoint && !lm.has_stereo)
    return Status::Error(lm.stereo_why.empty() ? "3D-3D needs a stereo sequence" : lm.stereo_why);
  const bool had_pairs = !lm.pairs.empty();
  ClearLandmarkPairs(lm);
  lm.mode = mode;
  lm.message = std::string(LandmarkModeName(mode)) + (had_pairs ? ": pairs cleared; " : ": ") +
               "click a point on the twin";
  return Status::Ok();
}

StatusOr<CloudPick> PickCloudPoint(const FrameCloud* cloud, int64_t sequence_id, int64_t frame,
                                   const Eigen::Matrix3d& K, const Eigen::Vector2d& pixel, double max_px) {
  if (!cloud || cloud->points.empty())
    return Status::Error("no stereo cloud: reconstruct the stereo cloud in the Register tab first");
  if (cloud->sequence_id != sequence_id || cloud->frame != frame)
    return Status::Error("the stereo cloud is of frame " + std::to_string(cloud->frame) +
                         ": reconstruct the stereo cloud of this frame in the Register tab first");
  std::optional<CloudPick> best;
  const double max_sq = max_px * max_px;
  for (size_t i = 0; i < cloud->points.size(); ++i) {
    const Eigen::Vector3d& p = cloud->points[i];
    if (!Projects(p)) continue;
    const Eigen::Vector2d px = Pinhole(K, p);
    const double d_sq = (px - pixel).squaredNorm();
    if (d_sq > max_sq) continue;
    // Nearest projection; on a (near) tie the point nearer the camera, as it is the one the user sees.
    if (best) {
      const double best_sq = best->distance_px * best->distance_px;
      if (d_sq > best_sq + 1e-9 || (std::abs(d_sq - best_sq) <= 1e-9 && p.z() >= best->point_in_cam.z())) continue;
    }
    best = CloudPick{i, p, px, std::sqrt(d_sq)};
  }
  if (!best) {
    char text[128];
    std::snprintf(text, sizeof(text), "no stereo cloud point within %.0f px of the click: click where the cloud is",
                  max_px);
    return Status::Error(text);
  }
  return *best;
}

Status BeginLandmarkPair(LandmarkState& lm, const Session& session, const Eigen::Vector3d& point_in_twin) {
  if (!point_in_twin.allFinite()) return Status::Error("the twin point is not finite");
  const bool other_frame = lm.sequence_id != session.sequence().id || lm.frame != session.frame();
  if (!lm.pairs.empty() && other_frame)
    return Status::Error("the pairs were picked on frame " + std::to_string(lm.frame) +
                         ": go back there or clear them");
  if (lm.pairs.empty()) {
    lm.sequence_id = session.sequence().id;
    lm.frame = session.frame();
  }
  if (!lm.pairs.empty() && !lm.pairs.back().has_pixel) {
    lm.pairs.back().point_in_twin = point_in_twin;
  } else {
    LandmarkPair pair;
    pair.point_in_twin = point_in_twin;
    lm.pairs.push_back(pair);
  }
  lm.message = lm.mode == LandmarkMode::kPoint ? "now click this point in the image (on the stereo cloud)"
                                               : "now click where this point is in the image";
  return Status::Ok();
}

Status CompleteLandmarkPair(LandmarkState& lm, const Session& session, const Eigen::Vector2d& pixel,
                            const FrameCloud* cloud) {
  if (lm.pairs.empty() || lm.pairs.back().has_pixel) return Status::Error("click a point on the twin first");
  if (lm.sequence_id != session.sequence().id || lm.frame != session.frame())
    return Status::Error("the pairs were picked on frame " + std::to_string(lm.frame) +
                         ": go back there or clear them");
  const CameraModel& cam = session.camera();
  if (!pixel.allFinite() || pixel.x() < -0.5 || pixel.y() < -0.5 || pixel.x() > cam.width - 0.5 ||
      pixel.y() > cam.height - 0.5)
    return Status::Error("the click is outside the image");
  LandmarkPair& pair = lm.pairs.back();
  if (lm.mode == LandmarkMode::kPoint) {
    auto pick = PickCloudPoint(cloud, session.sequence().id, session.frame(), session.camera().K(), pixel);
    if (!pick.ok()) return pick.status();
    pair.point_in_cam = pick->point_in_cam;
    pair.pixel = pick->pixel;
  } else {
    pair.pixel = pixel;
  }
  pair.has_pixel = true;
  ResolveLandmarks(lm, session);
  const int complete = CompleteLandmarkPairs(lm);
  const size_t need = MinLandmarkPairs(lm.mode);
  if (lm.solution) lm.message = std::to_string(complete) + " pairs: the proposed pose is the cyan ghost";
  else if (static_cast<size_t>(complete) < need)
    lm.message = std::to_string(complete) + " pair(s); " + std::to_string(need - static_cast<size_t>(complete)) +
                 " more to solve";
  else lm.message = lm.solve_error;
  return Status::Ok();
}

void RemoveLandmarkPair(LandmarkState& lm, const Session& session, size_t i) {
  if (i >= lm.pairs.size()) return;
  lm.pairs.erase(lm.pairs.begin() + static_cast<std::ptrdiff_t>(i));
  ResolveLandmarks(lm, session);
}

bool RemoveWorstLandmarkPair(LandmarkState& lm, const Session& session) {
  if (!lm.solution) return false;
  const std::vector<double>& r = lm.solution->residuals;
  std::optional<size_t> worst;
  for (size_t i = 0; i < r.size() && i < lm.pairs.size(); ++i)
    if (std::isfinite(r[i]) && (!worst || r[i] > r[*worst])) worst = i;
  if (!worst) return false;
  RemoveLandmarkPair(lm, session, *worst);
  return true;
}

void ClearLandmarkPairs(LandmarkState& lm) {
  lm.pairs.clear();
  lm.solution.reset();
  lm.solve_error.clear();
  lm.frame = -1;
  lm.sequence_id = 0;
}

int CompleteLandmarkPairs(const LandmarkState& lm) {
  return static_cast<int>(std::count_if(lm.pairs.begin(), lm.pairs.end(), [](const LandmarkPair& p) {
    return p.has_pixel;
  }));
}

StatusOr<LandmarkSolution> SolveLandmarks(const LandmarkState& lm, const Session& session) {
  const PatientTwin* twin = session.twin();
  if (!twin) return Status::Error("no twin loaded");
  if (!session.has_camera()) return Status::Error("the sequence has no camera");
  std::vector<size_t> used;
  for (size_t i = 0; i < lm.pairs.size(); ++i)
    if (lm.pairs[i].has_pixel) used.push_back(i);
  const size_t need = MinLandmarkPairs(lm.mode);
  if (used.size() < need)
    return Status::Error(std::string(LandmarkModeName(lm.mode)) + " needs " + std::to_string(need) + " pairs, " +
                         std::to_string(used.size()) + " so far");
  const Eigen::Matrix3d K = session.camera().K();
  LandmarkSolution sol;
  sol.mode = lm.mode;
  sol.sequence_id = lm.sequence_id;
  sol.frame = lm.frame;
  sol.pairs = static_cast<int>(used.size());
  sol.residuals.assign(lm.pairs.size(), kNaN);
  std::vector<Eigen::Vector3d> twin_points;
  for (size_t i : used) twin_points.push_back(lm.pairs[i].point_in_twin);
  std::vector<double> residuals;
  if (lm.mode == LandmarkMode::kPoint) {
    std::vector<Eigen::Vector3d> cam_points;
    for (size_t i : used) cam_points.push_back(lm.pairs[i].point_in_cam);
    auto r = RegisterPointPairs(twin_points, cam_points);
    if (!r.ok()) return r.status();
    sol.cam_from_twin = r->target_from_source;
    sol.rms = r->fre_mm;
    sol.max_residual = r->max_residual_mm;
    residuals = r->residuals_mm;
  } else {
    std::vector<Eigen::Vector2d> pixels;
    for (size_t i : used) pixels.push_back(lm.pairs[i].pixel);
    auto r = RegisterPixelPoints(pixels, twin_points, K);
    if (!r.ok()) return r.status();
    sol.cam_from_twin = r->cam_from_source;
    sol.rms = r->rmsd_px;
    sol.max_residual = r->max_residual_px;
    residuals = r->residuals_px;
  }
  for (size_t k = 0; k < used.size() && k < residuals.size(); ++k) sol.residuals[used[k]] = residuals[k];
  sol.label = FrameLabel(session, lm.frame, &sol.label_source);
  CompareWithLabel(sol, *twin, K);
  sol.figures = Figures(sol);
  return sol;
}

void ResolveLandmarks(LandmarkState& lm, const Session& session) {
  lm.solution.reset();
  lm.solve_error.clear();
  if (static_cast<size_t>(CompleteLandmarkPairs(lm)) < MinLandmarkPairs(lm.mode)) return;
  auto solved = SolveLandmarks(lm, session);
  if (solved.ok()) lm.solution = std::move(*solved);
  else lm.solve_error = solved.status().message();
}

bool RefreshLandmarkLabel(LandmarkState& lm, const Session& session) {
  if (!lm.solution || !session.twin() || !session.has_camera()) return false;
  LandmarkSolution& sol = *lm.solution;
  std::string source;
  const std::optional<Rigid3> label = FrameLabel(session, sol.frame, &source);
  const bool same = label.has_value() == sol.label.has_value() &&
                    (!label || (label->IsApprox(*sol.label, 1e-12, 1e-9) && source == sol.label_source));
  if (same) return false;
  sol.label = label;
  sol.label_source = label ? source : "";
  CompareWithLabel(sol, *session.twin(), session.camera().K());
  sol.figures = Figures(sol);
  return true;
}

void RefreshLandmarkPreview(PosePreview& preview, const LandmarkState& lm) {
  if (lm.solution) {
    const LandmarkSolution& s = *lm.solution;
    ShowPosePreviewAt(preview, s.sequence_id, s.frame, s.cam_from_twin, kLandmarkOwner, kLandmarkProvenance,
                      s.figures);
  } else if (preview.active && preview.owner == kLandmarkOwner) {
    ClearPosePreview(preview);
  }
}

}  // namespace twinlabel
