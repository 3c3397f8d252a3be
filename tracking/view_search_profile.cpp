#include "tracking/view_search_profile.h"

#include <cstdio>
#include <mutex>

namespace twinlabel {
namespace {

std::mutex& ProfileMutex() {
  static std::mutex mutex;
  return mutex;
}

ViewSearchProfile& Stored(ViewSearchKind kind) {
  static ViewSearchProfile profiles[2];
  return profiles[kind == ViewSearchKind::kReacquire ? 0 : 1];
}

}  // namespace

void ViewSearchProfile::Add(const ViewSearchProfile& o) {
  searches += o.searches;
  screened_out += o.screened_out;
  views_matched += o.views_matched;
  pnp_solved += o.pnp_solved;
  verify_renders += o.verify_renders;
  verified += o.verified;
  refined += o.refined;
  total_ms += o.total_ms;
  screen_ms += o.screen_ms;
  detect_ms += o.detect_ms;
  shortlist_ms += o.shortlist_ms;
  match_ms += o.match_ms;
  pnp_ms += o.pnp_ms;
  render_ms += o.render_ms;
  verify_ms += o.verify_ms;
  refine_ms += o.refine_ms;
}

std::string ViewSearchProfile::Summary() const {
  const double n = searches > 0 ? static_cast<double>(searches) : 1.0;
  const double total = total_ms > 0 ? total_ms : 1.0;
  std::string out;
  char line[160];
  const std::pair<const char*, double> stages[] = {
      {"screen (sharpness, mask)", screen_ms}, {"ORB on the query", detect_ms}, {"shortlist", shortlist_ms},
      {"matching + undistortion", match_ms},   {"RANSAC PnP", pnp_ms},         {"verification render", render_ms},
      {"verification checks", verify_ms},      {"template refinement", refine_ms}};
  double covered = 0;
  for (const auto& [name, ms] : stages) {
    std::snprintf(line, sizeof(line), "    %-26s %7.2f ms per search (%4.1f %%)\n", name, ms / n, 100.0 * ms / total);
    out += line;
    covered += ms;
  }
  std::snprintf(line, sizeof(line), "    %-26s %7.2f ms per search (%4.1f %%)\n", "other", (total_ms - covered) / n,
                100.0 * (total_ms - covered) / total);
  out += line;
  std::snprintf(line, sizeof(line), "    %-26s %7.2f ms per search\n", "total", total_ms / n);
  out += line;
  std::snprintf(line, sizeof(line),
                "    per search: %.2f views matched, %.2f PnP, %.2f renders, %.2f verified, %.1f refinements; "
                "%.1f %% screened out\n",
                views_matched / n, pnp_solved / n, verify_renders / n, verified / n, refined / n,
                100.0 * screened_out / n);
  out += line;
  return out;
}

ViewSearchProfile GlobalViewSearchProfile(ViewSearchKind kind) {
  std::lock_guard<std::mutex> lock(ProfileMutex());
  return Stored(kind);
}

void AddToGlobalViewSearchProfile(ViewSearchKind kind, const ViewSearchProfile& profile) {
  std::lock_guard<std::mutex> lock(ProfileMutex());
  Stored(kind).Add(profile);
}

void ResetGlobalViewSearchProfiles() {
  std::lock_guard<std::mutex> lock(ProfileMutex());
  Stored(ViewSearchKind::kReacquire) = ViewSearchProfile();
  Stored(ViewSearchKind::kLoopClosure) = ViewSearchProfile();
}

}  // namespace twinlabel
