#pragma once
// The trust grade of a proposed keyframe pose, from the figures the proposal chain verified it by: how well the
// twin's silhouette lies on the image edges, whether the snap settled, how well the edges fix the rotation, and
// whether snaps from different starts agree. Thresholds are calibrated on synthetic scenes with exact ground
// truth (tests/tracking/keyframe_proposal_test.cpp, bench/bench_proposals.cpp): no proposal worse than 3 mm mean
// vertex error is graded high there.
#include <string>
#include <vector>

namespace twinlabel {

enum class ProposalGrade {
  kHigh = 0,        // may be accepted in a batch (`twinlabel proposals --accept-grade high`)
  kReview = 1,      // plausible; an expert should look before accepting
  kNotTrusted = 2,  // the figures contradict the pose; shown last, never accepted in a batch
};
// "high", "review", "not_trusted".
const char* ProposalGradeName(ProposalGrade grade);
bool ProposalGradeFromName(const std::string& name, ProposalGrade* grade);

// The verification figures of one proposal.
struct ProposalFigures {
  bool converged = false;            // the snap stopped improving (ContourSnapResult::converged)
  double matched_share = 0;          // contour samples matched to an edge / sampled, last round (0..1)
  double edge_rms_px = 0;            // RMS distance of the matched contour to its edges after the snap (px)
  double edge_misfit = 0;            // mean robust edge cost over all contour samples, unmatched counted (px-like)
  double weakest_rotation_sigma_deg = 0;  // rotation uncertainty about its least constrained axis (deg)
  // Largest mean vertex distance (mm) between the chosen pose and the snaps from the other starts and from the
  // basin probes (a snap that failed counts as untrusted_min_start_spread_mm); 0 when only one snap ran.
  double start_spread_mm = 0;
  int snaps = 0;                     // snaps that ran and succeeded
};

struct ProposalGradeOptions {
  // High needs all of these (and convergence); not-trusted follows from any of the next group.
  double high_min_matched_share = 0.8;
  double high_max_edge_rms_px = 1.6;
  double high_max_edge_misfit = 1.6;
  double high_max_rotation_sigma_deg = 1.0;
  double high_max_start_spread_mm = 1.5;
  int high_min_snaps = 2;
  double untrusted_max_matched_share = 0.5;  // at or below: not trusted
  // At or above: not trusted. On the bench's held-out scenes (640x512) proposals within 1 mm end at 0.76-1.35 px,
  // the snaps stuck 3-7 mm off in a wrong basin at 2.02-2.26 px (the threshold was 3.0 before the snap measured from
  // the silhouette's boundary).
  double untrusted_min_edge_rms_px = 2.0;
  double untrusted_min_start_spread_mm = 4.0;
  // At or above: not trusted (0 = off). A snap can settle in a wrong basin on wrong edges with a small RMS over the
  // edges it matched (11 mm off at 1.54 px on one held-out scene) but it then misses more of the contour: on the
  // bench's tuning scenes (seeds 101-108, 201-208) proposals within 1 mm end at misfit <= 1.94, those over 2 mm off
  // at 2.21-2.70.
  double untrusted_min_edge_misfit = 2.0;
  bool Check() const {
    return high_min_matched_share >= 0 && high_min_matched_share <= 1 && high_max_edge_rms_px > 0 &&
           high_max_edge_misfit > 0 && high_max_rotation_sigma_deg > 0 && high_max_start_spread_mm >= 0 &&
           high_min_snaps >= 1 && untrusted_min_edge_rms_px > 0 && untrusted_min_edge_misfit >= 0 && untrusted_min_start_spread_mm >= 0;
  }
};

// The grade and, for anything below high, the reasons in words (e.g. "starts disagree by 3.2 mm").
ProposalGrade GradeProposal(const ProposalFigures& figures, const ProposalGradeOptions& options,
                            std::vector<std::string>* reasons);

}  // namespace twinlabel
