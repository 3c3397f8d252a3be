#include "labelling/track_settings_digest.h"

#include <cstdio>

namespace twinlabel {
namespace {

// Adding a field to one of these structs changes its size on the project's platform (x86-64 Linux, GCC): the
// static_asserts stop the build here until the field is written below (or listed in kExcluded), and the size
// is updated. The digest test checks each listed field by changing it.
static_assert(sizeof(PropagationOptions) == 840, "PropagationOptions changed: update TrackSettingsFields");
static_assert(sizeof(FeatureTrackerOptions) == 328, "FeatureTrackerOptions changed: update TrackSettingsFields");
static_assert(sizeof(FusionOptions) == 88, "FusionOptions changed: update TrackSettingsFields");
static_assert(sizeof(PnpOptions) == 40, "PnpOptions changed: update TrackSettingsFields");
static_assert(sizeof(TwinViewOptions) == 56, "TwinViewOptions changed: update TrackSettingsFields");
static_assert(sizeof(TemplateRefineOptions) == 32, "TemplateRefineOptions changed: update TrackSettingsFields");
static_assert(sizeof(FrameContentOptions) == 32, "FrameContentOptions changed: update TrackSettingsFields");
static_assert(sizeof(ViewDatabaseOptions) == 264, "ViewDatabaseOptions changed: update TrackSettingsFields");
static_assert(sizeof(StaticOverlayOptions) == 48, "StaticOverlayOptions changed: update TrackSettingsFields");

class Fields {
 public:
  void Add(const std::string& name, double v) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.17g", v);
    out_.emplace_back(name, text);
  }
  void Add(const std::string& name, int v) { out_.emplace_back(name, std::to_string(v)); }
  void Add(const std::string& name, bool v) { out_.emplace_back(name, v ? "1" : "0"); }
  void Add(const std::string& name, const std::vector<int>& v) {
    std::string text = "[";
    for (size_t i = 0; i < v.size(); ++i) {
      if (i > 0) text += ',';
      text += std::to_string(v[i]);
    }
    out_.emplace_back(name, text + "]");
  }
  std::vector<std::pair<std::string, std::string>> Take() { return std::move(out_); }

 private:
  std::vector<std::pair<std::string, std::string>> out_;
};

void AddPnp(Fields& f, const std::string& p, const PnpOptions& o) {
  f.Add(p + "ransac_threshold_px", o.ransac_threshold_px);
  f.Add(p + "ransac_iterations", o.ransac_iterations);
  f.Add(p + "ransac_confidence", o.ransac_confidence);
  f.Add(p + "min_inliers", o.min_inliers);
  f.Add(p + "refine_rounds", o.refine_rounds);
  f.Add(p + "prior_inlier_fraction_to_skip_ransac", o.prior_inlier_fraction_to_skip_ransac);
}

void AddView(Fields& f, const std::string& p, const TwinViewOptions& o) {
  f.Add(p + "raster_scale", o.raster_scale);
  f.Add(p + "erode_px", o.erode_px);
  f.Add(p + "image_margin_px", o.image_margin_px);
  f.Add(p + "depth_tolerance_mm", o.depth_tolerance_mm);
  f.Add(p + "depth_tolerance_ratio", o.depth_tolerance_ratio);
  f.Add(p + "structures", o.structures);
}

void AddRefine(Fields& f, const std::string& p, const TemplateRefineOptions& o) {
  f.Add(p + "half_size", o.half_size);
  f.Add(p + "max_iterations", o.max_iterations);
  f.Add(p + "epsilon_px", o.epsilon_px);
  f.Add(p + "max_shift_px", o.max_shift_px);
  f.Add(p + "min_ncc", o.min_ncc);
}

void AddTracker(Fields& f, const std::string& p, const FeatureTrackerOptions& o) {
  f.Add(p + "max_features", o.max_features);
  f.Add(p + "min_features", o.min_features);
  f.Add(p + "replenish_fraction", o.replenish_fraction);
  f.Add(p + "min_intensity", o.min_intensity);
  f.Add(p + "min_distance_px", o.min_distance_px);
  f.Add(p + "quality_level", o.quality_level);
  f.Add(p + "block_size", o.block_size);
  f.Add(p + "klt_window_px", o.klt_window_px);
  f.Add(p + "klt_levels", o.klt_levels);
  f.Add(p + "fb_threshold_px", o.fb_threshold_px);
  f.Add(p + "klt_iterations", o.klt_iterations);
  f.Add(p + "klt_epsilon_px", o.klt_epsilon_px);
  f.Add(p + "klt_fast_levels", o.klt_fast_levels);
  f.Add(p + "klt_fast_min_fraction", o.klt_fast_min_fraction);
  f.Add(p + "forward_backward_check", o.forward_backward_check);
  f.Add(p + "promote_age", o.promote_age);
  f.Add(p + "refine_templates", o.refine_templates);
  f.Add(p + "template_rescue_below", o.template_rescue_below);
  f.Add(p + "min_contrast", o.min_contrast);
  f.Add(p + "good_contrast", o.good_contrast);
  AddRefine(f, p + "refine.", o.refine);
  f.Add(p + "refresh_every", o.refresh_every);
  f.Add(p + "max_jump_mm", o.max_jump_mm);
  f.Add(p + "use_descriptors", o.use_descriptors);
  f.Add(p + "orb_features", o.orb_features);
  f.Add(p + "match_ratio", o.match_ratio);
  f.Add(p + "relocalise_radius_px", o.relocalise_radius_px);
  f.Add(p + "anchor_refresh_every", o.anchor_refresh_every);
  f.Add(p + "good_inliers", o.good_inliers);
  f.Add(p + "good_reprojection_px", o.good_reprojection_px);
  f.Add(p + "good_visible_fraction", o.good_visible_fraction);
  AddPnp(f, p + "pnp.", o.pnp);
  AddView(f, p + "view.", o.view);
}

void AddFusion(Fields& f, const std::string& p, const FusionOptions& o) {
  f.Add(p + "drift_correction", o.drift_correction);
  f.Add(p + "max_correction_mm", o.max_correction_mm);
  f.Add(p + "max_correction_rad", o.max_correction_rad);
  f.Add(p + "restart_error_frames", o.restart_error_frames);
  f.Add(p + "interpolate_gaps", o.interpolate_gaps);
  f.Add(p + "interpolated_confidence", o.interpolated_confidence);
  f.Add(p + "disagreement_scale_mm", o.disagreement_scale_mm);
  f.Add(p + "max_interpolated_frames", o.max_interpolated_frames);
  // pivot_in_twin and twin_radius_mm: replaced by the twin's centroid and radius (see kExcluded).
}

void AddContent(Fields& f, const std::string& p, const FrameContentOptions& o) {
  f.Add(p + "work_width", o.work_width);
  f.Add(p + "dark_level", o.dark_level);
  f.Add(p + "bright_level", o.bright_level);
  f.Add(p + "black_dark_fraction", o.black_dark_fraction);
  f.Add(p + "blank_contrast", o.blank_contrast);
}

void AddDatabase(Fields& f, const std::string& p, const ViewDatabaseOptions& o) {
  f.Add(p + "orb_features", o.orb_features);
  f.Add(p + "fast_threshold", o.fast_threshold);
  f.Add(p + "max_views", o.max_views);
  f.Add(p + "min_view_confidence", o.min_view_confidence);
  f.Add(p + "min_view_spacing", o.min_view_spacing);
  f.Add(p + "min_sharpness_ratio", o.min_sharpness_ratio);
  f.Add(p + "shortlist", o.shortlist);
  f.Add(p + "match_ratio", o.match_ratio);
  f.Add(p + "min_inliers", o.min_inliers);
  f.Add(p + "min_inlier_share", o.min_inlier_share);
  f.Add(p + "max_median_px", o.max_median_px);
  f.Add(p + "min_spread", o.min_spread);
  f.Add(p + "min_visible_fraction", o.min_visible_fraction);
  f.Add(p + "keyframe_preference", o.keyframe_preference);
  f.Add(p + "refine_matches", o.refine_matches);
  f.Add(p + "ap3p_ransac", o.ap3p_ransac);
  AddRefine(f, p + "refine.", o.refine);
  f.Add(p + "closure_min_inliers", o.closure_min_inliers);
  f.Add(p + "closure_max_median_px", o.closure_max_median_px);
  f.Add(p + "closure_min_spread", o.closure_min_spread);
  AddPnp(f, p + "pnp.", o.pnp);
  AddView(f, p + "view.", o.view);
}

void AddOverlay(Fields& f, const std::string& p, const StaticOverlayOptions& o) {
  f.Add(p + "scale", o.scale);
  f.Add(p + "still_level", o.still_level);
  f.Add(p + "still_share", o.still_share);
  f.Add(p + "min_frames", o.min_frames);
  f.Add(p + "min_edge", o.min_edge);
  f.Add(p + "every", o.every);
  f.Add(p + "grow_px", o.grow_px);
}

}  // namespace

const std::vector<std::string>& TrackSettingsExcluded() {
  static const std::vector<std::string> kExcluded = {
      "max_cached_frames",        // memory only: longer ranges are decoded again in chunks, the same frames
      "fusion.pivot_in_twin",     // TrackInterval replaces it by the twin's centroid
      "fusion.twin_radius_mm",    // and this by half the twin's bounding-box diagonal
      "database.parallel_views",  // where a search's PnP runs, not what it finds
  };
  return kExcluded;
}

std::vector<std::pair<std::string, std::string>> TrackSettingsFields(const PropagationOptions& o) {
  Fields f;
  AddTracker(f, "tracker.", o.tracker);
  AddFusion(f, "fusion.", o.fusion);
  f.Add("min_confidence", o.min_confidence);
  f.Add("max_lost_frames", o.max_lost_frames);
  f.Add("max_tracking_width", o.max_tracking_width);
  f.Add("reacquire", o.reacquire);
  f.Add("max_reacquire_stride", o.max_reacquire_stride);
  f.Add("max_backfill_frames", o.max_backfill_frames);
  f.Add("backfill_min_contrast", o.backfill_min_contrast);
  f.Add("track_across_gap_frames", o.track_across_gap_frames);
  f.Add("loop_closure_every", o.loop_closure_every);
  f.Add("loop_closure_min_mm", o.loop_closure_min_mm);
  f.Add("loop_closure_max_mm", o.loop_closure_max_mm);
  f.Add("loop_closure_sigmas", o.loop_closure_sigmas);
  f.Add("mask_static_overlay", o.mask_static_overlay);
  AddContent(f, "content.", o.content);
  AddDatabase(f, "database.", o.database);
  AddOverlay(f, "overlay.", o.overlay);
  return f.Take();
}

std::string TrackSettingsDigest(const PropagationOptions& options) {
  std::string text = "track-settings-v2;";
  for (const auto& [name, value] : TrackSettingsFields(options)) text += name + "=" + value + ";";
  return text;
}

}  // namespace twinlabel
