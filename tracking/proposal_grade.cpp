#include "tracking/proposal_grade.h"

#include <cstdio>

namespace twinlabel {
namespace {

std::string Format(const char* format, double value) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

}  // namespace

const char* ProposalGradeName(ProposalGrade grade) {
  switch (grade) {
    case ProposalGrade::kHigh: return "high";
    case ProposalGrade::kReview: return "review";
    case ProposalGrade::kNotTrusted: return "not_trusted";
  }
  return "not_trusted";
}

bool ProposalGradeFromName(const std::string& name, ProposalGrade* grade) {
  for (ProposalGrade g : {ProposalGrade::kHigh, ProposalGrade::kReview, ProposalGrade::kNotTrusted})
    if (name == ProposalGradeName(g)) {
      *grade = g;
      return true;
    }
  return false;
}

ProposalGrade GradeProposal(const ProposalFigures& f, const ProposalGradeOptions& o, std::vector<std::string>* reasons) {
  std::vector<std::string> untrusted, review;
  if (f.matched_share <= o.untrusted_max_matched_share)
    untrusted.push_back(Format("only %.0f %% of the contour found an edge", 100 * f.matched_share));
  if (f.edge_rms_px >= o.untrusted_min_edge_rms_px)
    untrusted.push_back(Format("the contour lies %.2f px (RMS) off the edges", f.edge_rms_px));
  if (o.untrusted_min_edge_misfit > 0 && f.edge_misfit >= o.untrusted_min_edge_misfit)
    untrusted.push_back(Format("the contour misses the edges (misfit %.2f)", f.edge_misfit));
  if (f.start_spread_mm >= o.untrusted_min_start_spread_mm)
    untrusted.push_back(Format("snaps from different starts disagree by %.1f mm", f.start_spread_mm));
  if (!f.converged) review.push_back("the snap was still moving at its last round");
  if (f.matched_share < o.high_min_matched_share)
    review.push_back(Format("%.0f %% of the contour found an edge", 100 * f.matched_share));
  if (f.edge_rms_px > o.high_max_edge_rms_px) review.push_back(Format("edge RMS %.2f px", f.edge_rms_px));
  if (f.edge_misfit > o.high_max_edge_misfit) review.push_back(Format("edge misfit %.2f", f.edge_misfit));
  if (f.weakest_rotation_sigma_deg > o.high_max_rotation_sigma_deg)
    review.push_back(Format("the edges fix the rotation only to %.1f deg", f.weakest_rotation_sigma_deg));
  if (f.start_spread_mm > o.high_max_start_spread_mm)
    review.push_back(Format("snaps from different starts disagree by %.1f mm", f.start_spread_mm));
  if (f.snaps < o.high_min_snaps) review.push_back("no second snap to compare with");
  const ProposalGrade grade = !untrusted.empty() ? ProposalGrade::kNotTrusted
                              : !review.empty()  ? ProposalGrade::kReview
                                                 : ProposalGrade::kHigh;
  if (reasons) {
    *reasons = untrusted;
    if (grade != ProposalGrade::kNotTrusted) *reasons = review;
  }
  return grade;
}

}  // namespace twinlabel
