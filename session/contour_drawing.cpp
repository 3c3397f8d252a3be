#include "session/contour_drawing.h"

#include <algorithm>
#include <limits>

namespace twinlabel {

void BeginContourDrawing(ContourDrawState& state, int64_t sequence_id, int64_t frame) {
  state.drawing = true;
  state.points.clear();
  state.freehand = false;
  state.sequence_id = sequence_id;
  state.frame = frame;
  state.selected_id = 0;
  state.dragged_vertex = -1;
}

void AddContourPoint(ContourDrawState& state, const Eigen::Vector2d& raw_px) {
  if (!state.drawing || !raw_px.allFinite()) return;
  if (!state.points.empty() && (raw_px - state.points.back()).norm() < 0.01) return;
  state.points.push_back(raw_px);
}

void AddFreehandPoint(ContourDrawState& state, const Eigen::Vector2d& raw_px, double min_spacing_px) {
  if (!state.drawing || !raw_px.allFinite()) return;
  if (!state.points.empty() && (raw_px - state.points.back()).norm() < std::max(min_spacing_px, 0.01)) return;
  state.points.push_back(raw_px);
}

void RemoveLastContourPoint(ContourDrawState& state) {
  if (state.drawing && !state.points.empty()) state.points.pop_back();
}

void CancelContourDrawing(ContourDrawState& state) {
  state.drawing = false;
  state.freehand = false;
  state.points.clear();
}

bool DrawingOnFrame(const ContourDrawState& state, int64_t sequence_id, int64_t frame) {
  return state.drawing && state.sequence_id == sequence_id && state.frame == frame;
}

StatusOr<ObservedContour> FinishedContour(const ContourDrawState& state) {
  if (!state.drawing) return Status::Error("no contour is being drawn (press C or Draw in Align > Contours)");
  ObservedContour c;
  c.sequence_id = state.sequence_id;
  c.frame = state.frame;
  c.structure = state.structure;
  c.points_px = state.points;
  c.closed = state.closed;
  if (c.structure.empty()) return Status::Error("pick the contour's structure in Align > Contours first");
  if (std::string why = ObservedContourProblem(c); !why.empty()) return Status::Error(why);
  return c;
}

double DistanceToPolyline(const std::vector<Eigen::Vector2d>& points, bool closed, const Eigen::Vector2d& p) {
  if (points.empty()) return std::numeric_limits<double>::infinity();
  if (points.size() == 1) return (p - points[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  const size_t segments = closed ? points.size() : points.size() - 1;
  for (size_t i = 0; i < segments; ++i) {
    const Eigen::Vector2d& a = points[i];
    const Eigen::Vector2d& b = points[(i + 1) % points.size()];
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (a + t * ab)).norm());
  }
  return best;
}

std::optional<ContourVertexHit> NearestContourVertex(const std::vector<ObservedContour>& contours,
                                                     const Eigen::Vector2d& raw_px, double radius_px) {
  std::optional<ContourVertexHit> best;
  for (size_t c = 0; c < contours.size(); ++c)
    for (size_t v = 0; v < contours[c].points_px.size(); ++v) {
      const double d = (contours[c].points_px[v] - raw_px).norm();
      if (d <= radius_px && (!best || d < best->distance_px)) best = ContourVertexHit{c, static_cast<int>(v), d};
    }
  return best;
}

std::optional<size_t> NearestContour(const std::vector<ObservedContour>& contours, const Eigen::Vector2d& raw_px,
                                     double radius_px) {
  std::optional<size_t> best;
  double best_d = radius_px;
  for (size_t c = 0; c < contours.size(); ++c) {
    const double d = DistanceToPolyline(contours[c].points_px, contours[c].closed, raw_px);
    if (d <= best_d) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

StatusOr<ObservedContour> WithVertexMoved(const ObservedContour& contour, int vertex, const Eigen::Vector2d& raw_px) {
  if (vertex < 0 || vertex >= static_cast<int>(contour.points_px.size()))
    return Status::Error("the contour has no vertex " + std::to_string(vertex));
  if (!raw_px.allFinite()) return Status::Error("a vertex cannot move to a NaN/inf position");
  ObservedContour out = contour;
  out.points_px[vertex] = raw_px;
  return out;
}

StatusOr<ObservedContour> WithVertexRemoved(const ObservedContour& contour, int vertex) {
  if (vertex < 0 || vertex >= static_cast<int>(contour.points_px.size()))
    return Status::Error("the contour has no vertex " + std::to_string(vertex));
  const size_t needed = contour.closed ? 3 : 2;
  if (contour.points_px.size() <= needed)
    return Status::Error(std::string("a ") + (contour.closed ? "closed contour" : "polyline") + " keeps at least " +
                         std::to_string(needed) + " points: delete the contour instead");
  ObservedContour out = contour;
  out.points_px.erase(out.points_px.begin() + vertex);
  return out;
}

}  // namespace twinlabel
