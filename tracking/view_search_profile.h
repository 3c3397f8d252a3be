#pragma once
// Where the view database's searches spend their time: wall-clock milliseconds per stage and counts, summed over
// searches. Each ViewDatabase keeps its own; every search is also added to a process-wide sum (thread-safe), which
// benchmarks read, since the databases live inside the track job.
#include <chrono>
#include <cstdint>
#include <string>

namespace twinlabel {

struct ViewSearchProfile {
  int64_t searches = 0;       // searches made (Reacquire or MatchKeyframe calls)
  int64_t screened_out = 0;   // of which refused before matching (too hazy or blurred, too few features)
  int64_t views_matched = 0;  // query-view descriptor matchings
  int64_t pnp_solved = 0;     // RANSAC PnP runs (views with enough ratio-test matches)
  int64_t verify_renders = 0; // twin renderings for verification (candidates passing the count checks)
  int64_t verified = 0;       // candidates that passed verification
  int64_t refined = 0;        // template refinements of single inliers
  // Milliseconds (wall clock) per stage; `total_ms` is the whole search, the stages do not cover it exactly.
  double total_ms = 0.0;
  double screen_ms = 0.0;     // sharpness of the query, its feature mask
  double detect_ms = 0.0;     // ORB on the query
  double shortlist_ms = 0.0;  // global appearance (thumbnails) and the shortlist
  double match_ms = 0.0;      // descriptor matching, ratio test, undistortion of the matched pixels
  double pnp_ms = 0.0;        // EPnP RANSAC + LM
  double render_ms = 0.0;     // the twin rendered at a candidate pose and its silhouette mask
  double verify_ms = 0.0;     // the other verification checks
  double refine_ms = 0.0;     // template refinement of the inliers and the pose solved again
  void Add(const ViewSearchProfile& other);
  // One line per stage: mean ms per search and share of the total, and the counts per search.
  std::string Summary() const;
};

enum class ViewSearchKind { kReacquire, kLoopClosure };

// The process-wide sums (every ViewDatabase since the start or the last reset).
ViewSearchProfile GlobalViewSearchProfile(ViewSearchKind kind);
void AddToGlobalViewSearchProfile(ViewSearchKind kind, const ViewSearchProfile& profile);
void ResetGlobalViewSearchProfiles();

// Adds the wall-clock time since its construction (or the last Lap) to a stage's milliseconds.
class StageTimer {
 public:
  StageTimer() : start_(std::chrono::steady_clock::now()) {}
  void Lap(double* ms) {
    const auto now = std::chrono::steady_clock::now();
    *ms += std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace twinlabel
