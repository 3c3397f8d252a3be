// The tracking settings digest (labelling/track_settings_digest.h) covers every option that changes a result:
// each one, changed on its own, changes the digest. The table below must name exactly the fields the digest
// lists, so a new option fails this test until it is both in the digest and here.
#include "labelling/track_settings_digest.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <set>

namespace twinlabel {
namespace {

using Mutator = std::function<void(PropagationOptions&)>;

const std::map<std::string, Mutator>& Mutators() {
  static const std::map<std::string, Mutator> m = {
      {"tracker.max_features", [](PropagationOptions& o) { o.tracker.max_features += 1; }},
      {"tracker.min_features", [](PropagationOptions& o) { o.tracker.min_features += 1; }},
      {"tracker.replenish_fraction", [](PropagationOptions& o) { o.tracker.replenish_fraction += 1e-9; }},
      {"tracker.min_intensity", [](PropagationOptions& o) { o.tracker.min_intensity += 1; }},
      {"tracker.min_distance_px", [](PropagationOptions& o) { o.tracker.min_distance_px += 0.5; }},
      {"tracker.quality_level", [](PropagationOptions& o) { o.tracker.quality_level *= 2; }},
      {"tracker.block_size", [](PropagationOptions& o) { o.tracker.block_size += 2; }},
      {"tracker.klt_window_px", [](PropagationOptions& o) { o.tracker.klt_window_px += 2; }},
      {"tracker.klt_levels", [](PropagationOptions& o) { o.tracker.klt_levels += 1; }},
      {"tracker.fb_threshold_px", [](PropagationOptions& o) { o.tracker.fb_threshold_px += 0.1; }},
      {"tracker.klt_iterations", [](PropagationOptions& o) { o.tracker.klt_iterations += 1; }},
      {"tracker.klt_epsilon_px", [](PropagationOptions& o) { o.tracker.klt_epsilon_px *= 2; }},
      {"tracker.klt_fast_levels", [](PropagationOptions& o) { o.tracker.klt_fast_levels += 1; }},
      {"tracker.klt_fast_min_fraction", [](PropagationOptions& o) { o.tracker.klt_fast_min_fraction -= 0.1; }},
      {"tracker.forward_backward_check",
       [](PropagationOptions& o) { o.tracker.forward_backward_check = !o.tracker.forward_backward_check; }},
      {"tracker.promote_age", [](PropagationOptions& o) { o.tracker.promote_age += 1; }},
      {"tracker.template_rescue_below", [](PropagationOptions& o) { o.tracker.template_rescue_below -= 0.1; }},
      {"tracker.min_contrast", [](PropagationOptions& o) { o.tracker.min_contrast += 0.01; }},
      {"tracker.good_contrast", [](PropagationOptions& o) { o.tracker.good_contrast += 0.05; }},
      {"tracker.refine_templates",
       [](PropagationOptions& o) { o.tracker.refine_templates = !o.tracker.refine_templates; }},
      {"tracker.refine.half_size", [](PropagationOptions& o) { o.tracker.refine.half_size += 1; }},
      {"tracker.refine.max_iterations", [](PropagationOptions& o) { o.tracker.refine.max_iterations += 1; }},
      {"tracker.refine.epsilon_px", [](PropagationOptions& o) { o.tracker.refine.epsilon_px *= 2; }},
      {"tracker.refine.max_shift_px", [](PropagationOptions& o) { o.tracker.refine.max_shift_px += 0.5; }},
      {"tracker.refine.min_ncc", [](PropagationOptions& o) { o.tracker.refine.min_ncc -= 0.05; }},
      {"tracker.refresh_every", [](PropagationOptions& o) { o.tracker.refresh_every += 1; }},
      {"tracker.max_jump_mm", [](PropagationOptions& o) { o.tracker.max_jump_mm += 1; }},
      {"tracker.use_descriptors",
       [](PropagationOptions& o) { o.tracker.use_descriptors = !o.tracker.use_descriptors; }},
      {"tracker.orb_features", [](PropagationOptions& o) { o.tracker.orb_features += 1; }},
      {"tracker.match_ratio", [](PropagationOptions& o) { o.tracker.match_ratio -= 0.05; }},
      {"tracker.relocalise_radius_px", [](PropagationOptions& o) { o.tracker.relocalise_radius_px += 1; }},
      {"tracker.anchor_refresh_every", [](PropagationOptions& o) { o.tracker.anchor_refresh_every += 1; }},
      {"tracker.good_inliers", [](PropagationOptions& o) { o.tracker.good_inliers += 1; }},
      {"tracker.good_reprojection_px", [](PropagationOptions& o) { o.tracker.good_reprojection_px += 0.1; }},
      {"tracker.good_visible_fraction", [](PropagationOptions& o) { o.tracker.good_visible_fraction += 0.1; }},
      {"tracker.pnp.ransac_threshold_px", [](PropagationOptions& o) { o.tracker.pnp.ransac_threshold_px += 0.5; }},
      {"tracker.pnp.ransac_iterations", [](PropagationOptions& o) { o.tracker.pnp.ransac_iterations += 1; }},
      {"tracker.pnp.ransac_confidence", [](PropagationOptions& o) { o.tracker.pnp.ransac_confidence -= 0.01; }},
      {"tracker.pnp.min_inliers", [](PropagationOptions& o) { o.tracker.pnp.min_inliers += 1; }},
      {"tracker.pnp.refine_rounds", [](PropagationOptions& o) { o.tracker.pnp.refine_rounds += 1; }},
      {"tracker.pnp.prior_inlier_fraction_to_skip_ransac",
       [](PropagationOptions& o) { o.tracker.pnp.prior_inlier_fraction_to_skip_ransac -= 0.05; }},
      {"tracker.view.raster_scale", [](PropagationOptions& o) { o.tracker.view.raster_scale = 1.0; }},
      {"tracker.view.erode_px", [](PropagationOptions& o) { o.tracker.view.erode_px += 1; }},
      {"tracker.view.image_margin_px", [](PropagationOptions& o) { o.tracker.view.image_margin_px += 1; }},
      {"tracker.view.depth_tolerance_mm", [](PropagationOptions& o) { o.tracker.view.depth_tolerance_mm += 0.5; }},
      {"tracker.view.depth_tolerance_ratio",
       [](PropagationOptions& o) { o.tracker.view.depth_tolerance_ratio += 0.01; }},
      {"tracker.view.structures", [](PropagationOptions& o) { o.tracker.view.structures = {0}; }},
      {"fusion.drift_correction",
       [](PropagationOptions& o) { o.fusion.drift_correction = !o.fusion.drift_correction; }},
      {"fusion.max_correction_mm", [](PropagationOptions& o) { o.fusion.max_correction_mm += 1; }},
      {"fusion.max_correction_rad", [](PropagationOptions& o) { o.fusion.max_correction_rad += 0.01; }},
      {"fusion.restart_error_frames", [](PropagationOptions& o) { o.fusion.restart_error_frames += 5; }},
      {"fusion.interpolate_gaps",
       [](PropagationOptions& o) { o.fusion.interpolate_gaps = !o.fusion.interpolate_gaps; }},
      {"fusion.interpolated_confidence", [](PropagationOptions& o) { o.fusion.interpolated_confidence += 0.1; }},
      {"fusion.disagreement_scale_mm", [](PropagationOptions& o) { o.fusion.disagreement_scale_mm += 1; }},
      {"min_confidence", [](PropagationOptions& o) { o.min_confidence += 0.05; }},
      {"max_lost_frames", [](PropagationOptions& o) { o.max_lost_frames += 1; }},
      {"max_tracking_width", [](PropagationOptions& o) { o.max_tracking_width = 0; }},
      {"fusion.max_interpolated_frames", [](PropagationOptions& o) { o.fusion.max_interpolated_frames += 1; }},
      {"reacquire", [](PropagationOptions& o) { o.reacquire = !o.reacquire; }},
      {"max_reacquire_stride", [](PropagationOptions& o) { o.max_reacquire_stride += 1; }},
      {"max_backfill_frames", [](PropagationOptions& o) { o.max_backfill_frames += 1; }},
      {"backfill_min_contrast", [](PropagationOptions& o) { o.backfill_min_contrast += 0.01; }},
      {"track_across_gap_frames", [](PropagationOptions& o) { o.track_across_gap_frames += 1; }},
      {"mask_static_overlay", [](PropagationOptions& o) { o.mask_static_overlay = !o.mask_static_overlay; }},
      {"loop_closure_every", [](PropagationOptions& o) { o.loop_closure_every += 1; }},
      {"loop_closure_min_mm", [](PropagationOptions& o) { o.loop_closure_min_mm += 0.1; }},
      {"loop_closure_max_mm", [](PropagationOptions& o) { o.loop_closure_max_mm += 1; }},
      {"loop_closure_sigmas", [](PropagationOptions& o) { o.loop_closure_sigmas += 1; }},
      {"content.work_width", [](PropagationOptions& o) { o.content.work_width += 8; }},
      {"content.dark_level", [](PropagationOptions& o) { o.content.dark_level += 1; }},
      {"content.bright_level", [](PropagationOptions& o) { o.content.bright_level -= 1; }},
      {"content.black_dark_fraction", [](PropagationOptions& o) { o.content.black_dark_fraction -= 0.01; }},
      {"content.blank_contrast", [](PropagationOptions& o) { o.content.blank_contrast += 1; }},
      {"database.orb_features", [](PropagationOptions& o) { o.database.orb_features += 1; }},
      {"database.fast_threshold", [](PropagationOptions& o) { o.database.fast_threshold += 1; }},
      {"database.max_views", [](PropagationOptions& o) { o.database.max_views += 1; }},
      {"database.min_view_confidence", [](PropagationOptions& o) { o.database.min_view_confidence -= 0.05; }},
      {"database.min_view_spacing", [](PropagationOptions& o) { o.database.min_view_spacing += 1; }},
      {"database.min_sharpness_ratio", [](PropagationOptions& o) { o.database.min_sharpness_ratio += 0.05; }},
      {"database.shortlist", [](PropagationOptions& o) { o.database.shortlist += 1; }},
      {"database.match_ratio", [](PropagationOptions& o) { o.database.match_ratio -= 0.05; }},
      {"database.min_inliers", [](PropagationOptions& o) { o.database.min_inliers += 1; }},
      {"database.min_inlier_share", [](PropagationOptions& o) { o.database.min_inlier_share += 0.05; }},
      {"database.max_median_px", [](PropagationOptions& o) { o.database.max_median_px += 0.1; }},
      {"database.min_spread", [](PropagationOptions& o) { o.database.min_spread += 0.05; }},
      {"database.min_visible_fraction", [](PropagationOptions& o) { o.database.min_visible_fraction += 0.01; }},
      {"database.keyframe_preference", [](PropagationOptions& o) { o.database.keyframe_preference -= 0.1; }},
      {"database.refine_matches", [](PropagationOptions& o) { o.database.refine_matches = !o.database.refine_matches; }},
      {"database.ap3p_ransac", [](PropagationOptions& o) { o.database.ap3p_ransac = !o.database.ap3p_ransac; }},
      {"database.refine.half_size", [](PropagationOptions& o) { o.database.refine.half_size += 1; }},
      {"database.refine.max_iterations", [](PropagationOptions& o) { o.database.refine.max_iterations += 1; }},
      {"database.refine.epsilon_px", [](PropagationOptions& o) { o.database.refine.epsilon_px *= 2; }},
      {"database.refine.max_shift_px", [](PropagationOptions& o) { o.database.refine.max_shift_px += 0.5; }},
      {"database.refine.min_ncc", [](PropagationOptions& o) { o.database.refine.min_ncc -= 0.05; }},
      {"database.closure_min_inliers", [](PropagationOptions& o) { o.database.closure_min_inliers += 1; }},
      {"database.closure_max_median_px", [](PropagationOptions& o) { o.database.closure_max_median_px += 0.1; }},
      {"database.closure_min_spread", [](PropagationOptions& o) { o.database.closure_min_spread += 0.1; }},
      {"database.pnp.ransac_threshold_px", [](PropagationOptions& o) { o.database.pnp.ransac_threshold_px += 0.5; }},
      {"database.pnp.ransac_iterations", [](PropagationOptions& o) { o.database.pnp.ransac_iterations += 1; }},
      {"database.pnp.ransac_confidence", [](PropagationOptions& o) { o.database.pnp.ransac_confidence -= 0.01; }},
      {"database.pnp.min_inliers", [](PropagationOptions& o) { o.database.pnp.min_inliers += 1; }},
      {"database.pnp.refine_rounds", [](PropagationOptions& o) { o.database.pnp.refine_rounds += 1; }},
      {"database.pnp.prior_inlier_fraction_to_skip_ransac",
       [](PropagationOptions& o) { o.database.pnp.prior_inlier_fraction_to_skip_ransac -= 0.1; }},
      {"database.view.raster_scale", [](PropagationOptions& o) { o.database.view.raster_scale = 1.0; }},
      {"database.view.erode_px", [](PropagationOptions& o) { o.database.view.erode_px += 1; }},
      {"database.view.image_margin_px", [](PropagationOptions& o) { o.database.view.image_margin_px += 1; }},
      {"database.view.depth_tolerance_mm", [](PropagationOptions& o) { o.database.view.depth_tolerance_mm += 0.5; }},
      {"database.view.depth_tolerance_ratio",
       [](PropagationOptions& o) { o.database.view.depth_tolerance_ratio += 0.01; }},
      {"database.view.structures", [](PropagationOptions& o) { o.database.view.structures = {0}; }},
      {"overlay.scale", [](PropagationOptions& o) { o.overlay.scale = 0.25; }},
      {"overlay.still_level", [](PropagationOptions& o) { o.overlay.still_level += 0.5; }},
      {"overlay.still_share", [](PropagationOptions& o) { o.overlay.still_share -= 0.05; }},
      {"overlay.min_frames", [](PropagationOptions& o) { o.overlay.min_frames += 1; }},
      {"overlay.min_edge", [](PropagationOptions& o) { o.overlay.min_edge += 1; }},
      {"overlay.every", [](PropagationOptions& o) { o.overlay.every += 1; }},
      {"overlay.grow_px", [](PropagationOptions& o) { o.overlay.grow_px += 1; }},
  };
  return m;
}

TEST(TrackSettingsDigest, EveryListedOptionChangesTheDigestAndOnlyItsOwnField) {
  const PropagationOptions base;
  const auto fields = TrackSettingsFields(base);
  std::set<std::string> listed;
  for (const auto& [name, value] : fields) EXPECT_TRUE(listed.insert(name).second) << "twice: " << name;
  std::set<std::string> tested;
  for (const auto& [name, mutate] : Mutators()) tested.insert(name);
  EXPECT_EQ(listed, tested) << "the digest and this test must name the same options";

  const std::string digest = TrackSettingsDigest(base);
  EXPECT_EQ(digest.rfind("track-settings-v2;", 0), 0u);
  for (const auto& [name, mutate] : Mutators()) {
    PropagationOptions changed = base;
    mutate(changed);
    EXPECT_NE(TrackSettingsDigest(changed), digest) << name;
    const auto after = TrackSettingsFields(changed);
    ASSERT_EQ(after.size(), fields.size());
    for (size_t i = 0; i < fields.size(); ++i) {
      if (fields[i].first == name) EXPECT_NE(after[i].second, fields[i].second) << name;
      else EXPECT_EQ(after[i].second, fields[i].second) << name << " also changed " << fields[i].first;
    }
  }
}

TEST(TrackSettingsDigest, OptionsThatCannotChangeAResultAreLeftOutByName) {
  const PropagationOptions base;
  const std::string digest = TrackSettingsDigest(base);
  PropagationOptions o = base;
  o.max_cached_frames = 17;
  o.fusion.pivot_in_twin = Eigen::Vector3d(1, 2, 3);
  o.fusion.twin_radius_mm = 7.0;
  o.database.parallel_views = !o.database.parallel_views;
  EXPECT_EQ(TrackSettingsDigest(o), digest);
  const std::set<std::string> excluded(TrackSettingsExcluded().begin(), TrackSettingsExcluded().end());
  EXPECT_EQ(excluded, (std::set<std::string>{"max_cached_frames", "fusion.pivot_in_twin", "fusion.twin_radius_mm",
                                             "database.parallel_views"}));
  for (const auto& [name, value] : TrackSettingsFields(base)) EXPECT_EQ(excluded.count(name), 0u) << name;
}

}  // namespace
}  // namespace twinlabel
