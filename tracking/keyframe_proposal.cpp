#include "tracking/keyframe_proposal.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <random>

#include "tracking/registration_metrics.h"
#include "tracking/silhouette_edges.h"

namespace twinlabel {
namespace {

// The structure whose vertices measure how far two poses are apart: the parenchyma, else the first structure.
const TriangleMesh& DistanceMesh(const PatientTwin& twin) {
  const int parenchyma = twin.FindRole(StructureRole::kParenchyma);
  return twin.structures[static_cast<size_t>(parenchyma >= 0 ? parenchyma : 0)].mesh;
}

// The k-th probe around a pose: a turn about twin axis k % 3 and a shift along axis (k + 1) % 3, signs alternating.
Rigid3 Probe(const Rigid3& cam_from_twin, int k, double mm, double deg) {
  const double sign = (k / 3) % 2 == 0 ? 1.0 : -1.0;
  const Eigen::Vector3d turn_axis = Eigen::Vector3d::Unit(k % 3), shift_axis = Eigen::Vector3d::Unit((k + 1) % 3);
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(sign * deg * M_PI / 180, turn_axis)), sign * mm * shift_axis);
  return cam_from_twin * delta;
}

// The k-th rescue disturbance: a turn of deg about, and a shift of mm along, two directions drawn from a fixed
// sequence (the same for every frame, so a proposal is reproducible).
Rigid3 RescueProbe(const Rigid3& cam_from_twin, int k, double mm, double deg) {
  std::mt19937 rng(static_cast<uint32_t>(7919 + k));
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  Eigen::Vector3d shift(n(rng), n(rng), n(rng));
  const Rigid3 delta(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized())),
                     shift.normalized() * mm);
  return cam_from_twin * delta;
}

struct Snapped {
  ProposalStart start;
  ContourSnapResult snap;
};

}  // namespace

ContourSnapOptions ProposalSnapOptions() {
  ContourSnapOptions options;
  options.translation_first_px = {6};
  return options;
}

const char* ProposalStartKindName(ProposalStartKind kind) {
  switch (kind) {
    case ProposalStartKind::kLearned: return "learned";
    case ProposalStartKind::kTracked: return "tracked";
    case ProposalStartKind::kGiven: return "given";
    case ProposalStartKind::kNeighbour: return "neighbour";
  }
  return "given";
}

StatusOr<KeyframeProposal> ProposeKeyframe(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                           const std::vector<ProposalStart>& starts,
                                           const KeyframeProposalOptions& options) {
  if (!options.Check()) return Status::Error("invalid keyframe proposal options");
  if (starts.empty()) return Status::Error("no start pose for the proposal (give a model or track the sequence)");
  if (twin.structures.empty()) return Status::Error("the twin has no structures");
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Status::Error("the proposal chain needs an 8-bit grey or BGR image");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  const auto t0 = std::chrono::steady_clock::now();
  // The image's view (smoothed grey, gradients, the twin's renderer), prepared once for every snap and misfit below.
  std::vector<SilhouetteEdgeView> edge_view(1);
  if (Status s = PrepareSilhouetteEdgeView(image, camera, Rigid3::Identity(), twin, options.snap, "image", &edge_view[0]);
      !s.ok())
    return s;
  const std::vector<ProposalStart>& all = starts;
  std::vector<Snapped> snapped;
  std::string errors;
  for (const ProposalStart& start : all) {
    auto r = SnapContourInViews(edge_view, start.cam_from_twin, options.snap);
    if (r.ok()) {
      snapped.push_back({start, *r});
    } else {
      errors += std::string(errors.empty() ? "" : "; ") + ProposalStartKindName(start.kind) + ": " + r.status().message();
    }
  }
  if (snapped.empty()) return Status::Error("no start could be snapped (" + errors + ")");
  // The snap that fits the edges best (its misfit over every contour sample, unmatched counted).
  auto misfit = [](const Snapped& s) { return s.snap.edge_misfit > 0 ? s.snap.edge_misfit : s.snap.rms_px; };
  size_t best = 0;
  for (size_t i = 1; i < snapped.size(); ++i)
    if (misfit(snapped[i]) < misfit(snapped[best])) best = i;
  const Snapped& chosen = snapped[best];
  KeyframeProposal out;
  ProposalFigures& f = out.figures;
  // Makes a snap the choice: its pose and figures (misfit: at the last search range, options.snap's samples).
  auto take = [&](const ContourSnapResult& r, double edge_misfit) {
    out.cam_from_twin = r.cam_from_twin;
    out.snap = r;
    f.converged = r.converged;
    f.matched_share = r.sampled > 0 ? static_cast<double>(r.matched) / r.sampled : 0.0;
    f.edge_rms_px = r.rms_px;
    f.edge_misfit = edge_misfit;
    f.weakest_rotation_sigma_deg = r.weakest_rotation_sigma_deg;
  };
  take(chosen.snap, misfit(chosen));
  out.start_kind = chosen.start.kind;
  out.start_cam_from_twin = chosen.start.cam_from_twin;
  f.snaps = static_cast<int>(snapped.size());
  const TriangleMesh& mesh = DistanceMesh(twin);
  // The spread between the starts' snaps counts those that fit about as well as the chosen one: a start whose snap
  // fits clearly worse (the chosen misfit under 1 - adopt_margin of its) ended in a worse basin, which is the start's
  // failure rather than two fits the edges cannot tell apart (e.g. a network's prediction 50 mm off beside a
  // neighbouring frame's good pose).
  for (const Snapped& s : snapped)
    if (!(misfit(chosen) < (1 - options.adopt_margin) * misfit(s)))
      f.start_spread_mm = std::max(f.start_spread_mm, MeanVertexError(mesh, s.snap.cam_from_twin, out.cam_from_twin));
  ContourSnapOptions probe_options = options.snap;
  probe_options.translation_first_px.clear();
  // The probes around the choice; a probe that fits the edges clearly better becomes the choice, probed again.
  const bool can_adopt = options.max_adoptions > 0 && options.probes > 0;
  const double range = options.snap.search_px.back();
  double chosen_misfit = can_adopt ? SilhouetteEdgeMisfit(edge_view, out.cam_from_twin, range, options.snap) : 0.0;
  double probe_spread = 0;
  int rescues_left = options.rescue_probes > 0 ? 1 : 0;
  // The best probe of a pass that fits the edges clearly better than the choice (misfit under 1 - adopt_margin of
  // the choice's); consider() scores a probe's snap and keeps it when it is that.
  std::optional<ContourSnapResult> better;
  double better_misfit = 0;
  auto consider = [&](const ContourSnapResult& r) {
    const double m = SilhouetteEdgeMisfit(edge_view, r.cam_from_twin, range, options.snap);
    if (!(m < (1 - options.adopt_margin) * chosen_misfit && m < better_misfit)) return false;
    better = r;
    better->edge_misfit = m;
    better_misfit = m;
    return true;
  };
  for (int pass = 0; pass <= options.max_adoptions; ++pass) {
    probe_spread = 0;
    better.reset();
    better_misfit = chosen_misfit;
    for (int k = 0; k < options.probes; ++k) {
      auto r = SnapContourInViews(edge_view, Probe(out.cam_from_twin, k, options.probe_mm, options.probe_deg),
                                  probe_options);
      ++f.snaps;
      // A probe that cannot snap at all did not come back either.
      probe_spread = std::max(probe_spread, r.ok() ? MeanVertexError(mesh, r->cam_from_twin, out.cam_from_twin)
                                                   : options.grade.untrusted_min_start_spread_mm);
      if (r.ok() && can_adopt && pass < options.max_adoptions) consider(*r);
    }
    for (int k = 0; can_adopt && pass < options.max_adoptions && k < options.escape_probes; ++k) {
      auto r = SnapContourInViews(edge_view,
                                  Probe(out.cam_from_twin, k + 3, options.escape_mm, options.escape_deg), probe_options);
      if (!r.ok()) continue;
      ++f.snaps;
      consider(*r);
    }
    // Still a doubtful fit after the last adoption: look farther once (the probes then run again around a
    // rescued pose, with one more adoption allowed).
    if (!better && can_adopt && rescues_left > 0 &&
        (chosen_misfit > options.rescue_above_misfit || out.snap.rms_px > options.rescue_above_rms_px)) {
      --rescues_left;
      // A rescue snap only has to land in the basin (an adopted one is probed with full snaps): fewer contour
      // samples, and no rounds beyond the search schedule.
      ContourSnapOptions rescue_options = probe_options;
      rescue_options.samples = options.rescue_samples;
      rescue_options.extra_rounds = 0;
      for (int k = 0; k < options.rescue_probes; ++k) {
        auto r = SnapContourInViews(edge_view, RescueProbe(out.cam_from_twin, k, options.rescue_mm, options.rescue_deg),
                                    rescue_options);
        if (!r.ok()) continue;
        ++f.snaps;
        if (consider(*r) && better_misfit <= options.rescue_above_misfit) break;  // no longer doubtful: enough looking
      }
      if (better && pass == options.max_adoptions) --pass;  // probe the rescued pose once more
    }
    if (!better) break;
    // Adopt: the figures are the adopted snap's, and the probes run again around it.
    take(*better, better_misfit);
    chosen_misfit = better_misfit;
    ++out.adoptions;
    // The starts' snaps fit worse than the adopted one: its agreement is judged by the probes around it.
    f.start_spread_mm = 0;
  }
  f.start_spread_mm = std::max(f.start_spread_mm, probe_spread);
  // A start that failed to snap at all is a disagreement too.
  if (snapped.size() < all.size())
    f.start_spread_mm = std::max(f.start_spread_mm, options.grade.untrusted_min_start_spread_mm);
  // Polish: the final choice snapped once more with more contour samples (less jitter in the matches) and a
  // narrower last range, kept when it fits at least as well by the same many samples; the figures are then the
  // polished snap's. A doubtful fit (the rescue's trigger) is polished too, but polishing a wrong basin makes it
  // look better: its grade is no better than the unpolished figures' (their reasons added, marked, when that
  // lowers it).
  const bool doubtful = f.edge_misfit > options.rescue_above_misfit || f.edge_rms_px > options.rescue_above_rms_px;
  const ProposalFigures unpolished = f;
  if (options.polish_samples > 0 && (options.polish_doubtful || !doubtful)) {
    ContourSnapOptions polish = probe_options;
    polish.samples = options.polish_samples;
    polish.search_px = options.polish_search_px;
    const double polish_range = polish.search_px.back();
    auto r = SnapContourInViews(edge_view, out.cam_from_twin, polish);
    ++f.snaps;
    if (r.ok() && SilhouetteEdgeMisfit(edge_view, r->cam_from_twin, polish_range, polish) <=
                      SilhouetteEdgeMisfit(edge_view, out.cam_from_twin, polish_range, polish)) {
      take(*r, SilhouetteEdgeMisfit(edge_view, r->cam_from_twin, range, options.snap));
      out.polished = true;
    }
  }
  out.grade = GradeProposal(f, options.grade, &out.reasons);
  if (doubtful && out.polished) {
    std::vector<std::string> before;
    const ProposalGrade grade_before = GradeProposal(unpolished, options.grade, &before);
    if (grade_before > out.grade) {  // the unpolished figures' reasons say why it is not graded higher
      out.grade = grade_before;
      for (const std::string& reason : before) out.reasons.push_back("before the polish: " + reason);
    }
  }
  if (snapped.size() < all.size()) out.reasons.push_back("a start failed to snap: " + errors);
  out.cpu_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace twinlabel
