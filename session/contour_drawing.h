#pragma once
// Drawing and editing observed contours on the frame (Align > Contours, the viewport's contour mode), without ImGui
// so that tests drive it: a contour being drawn (clicked polyline points and freehand drags), the selected stored
// contour and a vertex being dragged. Points are raw (distorted) video pixels, as stored
// (labelling/observed_contour.h); the viewport converts its screen positions before calling in. Nothing here writes
// the project: a finished, moved or shortened contour is handed to Session's contour edits (undoable, audited).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "labelling/observed_contour.h"

namespace twinlabel {

struct ContourDrawState {
  bool drawing = false;                 // viewport clicks and drags add points to `points`
  std::vector<Eigen::Vector2d> points;  // the contour being drawn (raw px)
  bool freehand = false;                // a left drag is adding points now
  std::string structure;                // the structure a new contour is of (a twin structure name)
  bool closed = true;                   // a new contour is a closed outline (else an open polyline)
  int64_t sequence_id = 0;              // the frame the drawing belongs to
  int64_t frame = -1;
  int64_t selected_id = 0;              // the selected stored contour (0: none)
  int dragged_vertex = -1;              // a vertex of the selected contour being dragged (-1: none)
  Eigen::Vector2d dragged_to = Eigen::Vector2d::Zero();  // where it is now (raw px; stored at the release)
};

// Freehand: a drag adds a point once the cursor is this far (screen px) from the last one.
inline constexpr double kFreehandSpacingScreenPx = 4.0;

// Starts drawing a new contour on a frame (a drawing in progress is dropped; the selection is cleared).
void BeginContourDrawing(ContourDrawState& state, int64_t sequence_id, int64_t frame);
// Adds a clicked point; ignored when not drawing, non-finite, or within 0.01 px of the last point.
void AddContourPoint(ContourDrawState& state, const Eigen::Vector2d& raw_px);
// Adds a point of a freehand drag when it lies at least min_spacing_px (raw px) from the last point.
void AddFreehandPoint(ContourDrawState& state, const Eigen::Vector2d& raw_px, double min_spacing_px);
// Drops the last point (Backspace while drawing).
void RemoveLastContourPoint(ContourDrawState& state);
// Stops drawing and drops the points (Esc).
void CancelContourDrawing(ContourDrawState& state);
// True while a drawing of this frame is in progress.
bool DrawingOnFrame(const ContourDrawState& state, int64_t sequence_id, int64_t frame);

// The drawn contour as it would be stored (Enter): structure, points, closed flag; an error says why it cannot be
// (no structure chosen, too few points: 3 closed, 2 open). Drawing state is unchanged.
StatusOr<ObservedContour> FinishedContour(const ContourDrawState& state);

// A vertex of one of `contours` within radius_px (raw px) of `raw_px`: the nearest one, as (contour index, vertex).
struct ContourVertexHit {
  size_t contour = 0;
  int vertex = 0;
  double distance_px = 0;
};
std::optional<ContourVertexHit> NearestContourVertex(const std::vector<ObservedContour>& contours,
                                                     const Eigen::Vector2d& raw_px, double radius_px);
// The contour whose polyline (closed or open) passes nearest `raw_px`, within radius_px: its index.
std::optional<size_t> NearestContour(const std::vector<ObservedContour>& contours, const Eigen::Vector2d& raw_px,
                                     double radius_px);
// Distance (px) from a point to a polyline (closing segment included when closed).
double DistanceToPolyline(const std::vector<Eigen::Vector2d>& points, bool closed, const Eigen::Vector2d& p);

// The contour with vertex `vertex` moved to `raw_px`, or removed; an error when the index is out of range or too few
// points would remain (then delete the contour instead).
StatusOr<ObservedContour> WithVertexMoved(const ObservedContour& contour, int vertex, const Eigen::Vector2d& raw_px);
StatusOr<ObservedContour> WithVertexRemoved(const ObservedContour& contour, int vertex);

}  // namespace twinlabel
