#pragma once
// The proposal chain for one frame: every start the caller has (the learned network's pose, the tracked pose) is
// contour-snapped to the image edges; the snaps are verified against each other and against the edges (matched
// share, edge RMS and misfit, rotation conditioning, the spread between snaps) and the best becomes a proposed
// keyframe pose with its figures and a trust grade. The chosen snap is also probed: disturbed by a few mm / deg
// and snapped again, it must come back, so "the snaps agree" is tested even with a single start. Poses are cam_from_twin (OpenCV camera, mm); the image is the raw (distorted) frame.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "core/twin.h"
#include "tracking/contour_snap.h"
#include "tracking/proposal_grade.h"

namespace twinlabel {

// Where a start pose came from (decides the provenance of an accepted proposal).
enum class ProposalStartKind {
  kLearned = 0,  // the pose network's prediction
  kTracked = 1,  // the frame's tracked (stored) pose
  kGiven = 2,    // any other pose the caller gives
  kNeighbour = 3,  // a nearby frame's proposal (the same run)
};
// "learned", "tracked", "given", "neighbour".
const char* ProposalStartKindName(ProposalStartKind kind);

struct ProposalStart {
  ProposalStartKind kind = ProposalStartKind::kGiven;
  Rigid3 cam_from_twin;
};

// The chain's contour snap: the snap's defaults with one translation-first candidate (6 px) instead of three; the
// probe adoption below finds what the others would, at less cost (bench/bench_proposals: 83 % within 1 mm against
// 81 % with all three).
ContourSnapOptions ProposalSnapOptions();

struct KeyframeProposalOptions {
  ContourSnapOptions snap = ProposalSnapOptions();
  ProposalGradeOptions grade;
  // Basin probes: the chosen snap is disturbed by each of these (twin frame: a turn of probe_deg about one axis
  // through the twin's origin, then a shift of probe_mm along another) and snapped again (a single snap, without
  // the translation-first candidates: cheaper); a pose that the snap does not find again from nearby is not
  // trusted. The spread between the snaps is ProposalFigures::start_spread_mm. 0 probes = none.
  int probes = 3;
  double probe_mm = 3.0;
  double probe_deg = 3.0;
  // A probe whose snap fits the edges clearly better (edge misfit at the snap's last search range below
  // (1 - adopt_margin) times the chosen one's) is adopted as the new choice and probed again, up to max_adoptions
  // times (0 = probes only verify, the chain before this option): on synthetic scenes the snap's wrong fits 3-5 mm
  // off have about twice the misfit of the truth (bench/bench_proposals), so a probe that lands in the true basin wins.
  // An adopted choice's spread (ProposalFigures::start_spread_mm) is that of the probes around it only.
  int max_adoptions = 2;
  double adopt_margin = 0.15;
  // Escape probes: farther disturbances (escape_mm / escape_deg; the probes' turn and shift axes, both signs)
  // snapped only to look for a better fit to adopt, not counted in the spread (from that far a right pose need not
  // come back). The snap's wrong basins are wide enough that the 3 mm / 3 deg probes often return to them.
  int escape_probes = 6;
  double escape_mm = 6.0;
  double escape_deg = 6.0;
  // Rescue probes: when the choice still fits the edges worse than a high grade allows after the adoptions (edge
  // misfit above rescue_above_misfit, or edge RMS above rescue_above_rms_px), up to this many disturbances in fixed
  // pseudo-random directions (a turn of rescue_deg about one axis and a shift of rescue_mm along another, through
  // the twin's origin) are snapped to look for a better fit, once per proposal; one that fits clearly better
  // (adopt_margin) is adopted and probed as above, and the looking stops at the first that is no longer doubtful
  // (0 = none). A rescue snap samples rescue_samples contour points and stops at the end of the search schedule (it
  // only has to land in the basin). The wrong fits left after the escape probes sit in basins whose rim the 6 mm /
  // 6 deg probes along the twin's axes do not cross (bench/bench_proposals; figures in docs/proposals.md).
  int rescue_probes = 24;
  int rescue_samples = 120;
  double rescue_mm = 8.0;
  double rescue_deg = 8.0;
  double rescue_above_misfit = 1.6;
  double rescue_above_rms_px = 1.6;
  // Polish: the final choice is snapped once more with this many contour samples over polish_search_px (no
  // translation-first candidates) and the result kept when it fits the edges at least as well, measured with the
  // same many samples (0 = no polish). Twice the samples and a narrower last range
  // halve the jitter of the matches: bench/bench_proposals, held-out seeds 201-208, 88 -> 94 % within 1 mm, median
  // 0.38 -> 0.25 mm, for one more snap.
  int polish_samples = 400;
  std::vector<double> polish_search_px = {4, 3};
  // Polish a doubtful choice too (false: left as it is, the chain of session 11). Polishing a wrong basin makes it
  // look better, so a polished doubtful choice is graded no better than its figures before the polish would be
  // (when that lowers the grade, their reasons are added: "before the polish: ..."); the pose and the figures are
  // the polished snap's.
  bool polish_doubtful = true;
  bool Check() const {
    return snap.Check() && grade.Check() && (polish_samples == 0 || polish_samples >= 12) && !polish_search_px.empty() && rescue_probes >= 0 && rescue_samples >= 12 && rescue_mm >= 0 && rescue_deg >= 0 && rescue_above_misfit >= 0 &&
           rescue_above_rms_px >= 0 && probes >= 0 && probe_mm >= 0 && probe_deg >= 0 && max_adoptions >= 0 &&
           adopt_margin >= 0 && adopt_margin < 1 && escape_probes >= 0 && escape_mm >= 0 && escape_deg >= 0;
  }
};

struct KeyframeProposal {
  Rigid3 cam_from_twin;
  ProposalStartKind start_kind = ProposalStartKind::kGiven;  // the start whose snap was chosen
  Rigid3 start_cam_from_twin;
  ContourSnapResult snap;  // the chosen snap
  ProposalFigures figures;
  ProposalGrade grade = ProposalGrade::kNotTrusted;
  std::vector<std::string> reasons;  // why it is not high ("" list when high)
  int adoptions = 0;                 // probes adopted as the choice (KeyframeProposalOptions::max_adoptions)
  bool polished = false;             // the polish snap was kept (KeyframeProposalOptions::polish_samples)
  double cpu_ms = 0;                 // wall time of the chain on this frame (one thread)
};

// Runs the chain on one frame. Fails on bad input or when no start could be snapped (every snap's error joined).
StatusOr<KeyframeProposal> ProposeKeyframe(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                           const std::vector<ProposalStart>& starts,
                                           const KeyframeProposalOptions& options = {});

}  // namespace twinlabel
