#include "labelling/synthetic_contours.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "labelling/sequence_context.h"
#include "tracking/contour_metrics.h"

namespace twinlabel {

StatusOr<SyntheticContourResult> StoreSyntheticContours(ProjectStore& store, const SequenceRecord& sequence,
                                                        const std::map<int64_t, Rigid3>& cam_from_twin_by_frame,
                                                        const SyntheticContourOptions& options) {
  if (!options.Check()) return Status::Error("invalid synthetic contour options");
  StatusOr<SequenceContext> ctx = LoadSequenceContext(store, sequence, /*open_video=*/false);
  if (!ctx.ok()) return ctx.status();
  const PatientTwin& twin = ctx->twin;
  std::vector<int> indices;
  if (options.structures.empty()) {
    for (StructureRole role : {StructureRole::kParenchyma, StructureRole::kTumour})
      if (const int i = twin.FindRole(role); i >= 0) indices.push_back(i);
  } else {
    for (const std::string& name : options.structures) {
      const int i = twin.FindName(name);
      if (i < 0) return Status::Error("unknown structure '" + name + "' in the twin of sequence " + sequence.name);
      indices.push_back(i);
    }
  }
  ContourMetricsOptions render;
  render.supersample = options.supersample;
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  SyntheticContourResult result;
  const Status s = store.RunInTransaction([&]() -> Status {
    for (const auto& entry : cam_from_twin_by_frame) {
      for (int index : indices) {
        StatusOr<std::vector<OutlinePolyline>> outline =
            ProjectStructureOutline(ctx->camera, twin, index, entry.second, render);
        if (!outline.ok()) return outline.status();
        if (outline->empty()) ++result.not_in_view;
        for (const OutlinePolyline& line : *outline) {
          ObservedContour c;
          c.sequence_id = sequence.id;
          c.frame = entry.first;
          c.structure = twin.structures[static_cast<size_t>(index)].name;
          c.closed = true;
          // Every outline point closer than spacing_px to the last kept one is dropped.
          for (const Eigen::Vector2d& p : line.points)
            if (c.points_px.empty() || (p - c.points_px.back()).norm() >= options.spacing_px) c.points_px.push_back(p);
          if (c.points_px.size() < 3) continue;
          if (options.hidden_fraction > 0) {
            // One visible arc of the outline, from a random start: an open polyline.
            const size_t n = c.points_px.size();
            const size_t keep =
                std::max<size_t>(2, static_cast<size_t>(std::lround((1.0 - options.hidden_fraction) * n)));
            const size_t start = std::uniform_int_distribution<size_t>(0, n - 1)(rng);
            std::vector<Eigen::Vector2d> arc;
            for (size_t k = 0; k < keep; ++k) arc.push_back(c.points_px[(start + k) % n]);
            c.points_px = std::move(arc);
            c.closed = false;
          }
          if (options.noise_px > 0)
            for (Eigen::Vector2d& p : c.points_px) {
              const double dy = noise(rng);  // y first on every compiler (argument order is not fixed; gcc's was)
              const double dx = noise(rng);
              p += options.noise_px * Eigen::Vector2d(dx, dy);
              p.x() = std::clamp(p.x(), -0.5, ctx->camera.width - 0.5);
              p.y() = std::clamp(p.y(), -0.5, ctx->camera.height - 0.5);
            }
          StatusOr<int64_t> id = store.AddObservedContour(c, "synth_contour");
          if (!id.ok()) return id.status();
          ++result.stored;
        }
      }
    }
    return Status::Ok();
  });
  if (!s.ok()) return s;
  return result;
}

}  // namespace twinlabel
