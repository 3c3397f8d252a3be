#pragma once
// An observed contour (schema v5): a polyline an expert drew on one frame where a structure of the twin is seen (the
// tumour's margin, the organ's occluding outline, a vessel). Points are raw (distorted) video pixels with the first
// pixel's centre at (0, 0), as the frame is decoded.
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel {

struct ObservedContour {
  int64_t id = 0;           // assigned by the store (0 = new)
  int64_t sequence_id = 0;
  int64_t frame = 0;        // 0-based decoded frame index
  std::string structure;    // name of a structure of the sequence's twin
  std::vector<Eigen::Vector2d> points_px;  // raw video pixels, in drawing order
  bool closed = true;       // closed outline (last point joins the first) or open polyline
  std::string author;       // set by the store when empty
  std::string created_at;   // ISO 8601 UTC, set by the store when empty
};

// Why a contour cannot be stored (empty when it can): no structure, too few points (2 open, 3 closed), NaN/inf or
// negative points, or points farther than `width` x `height` pixels when those are positive.
std::string ObservedContourProblem(const ObservedContour& contour, int width = 0, int height = 0);

// {"id", "sequence_id", "frame", "structure", "points": [[x, y], ...], "closed", "author", "created_at"}.
nlohmann::json ObservedContourToJson(const ObservedContour& contour);
// The inverse of ObservedContourToJson (missing id/sequence_id/author/created_at are left default).
StatusOr<ObservedContour> ObservedContourFromJson(const nlohmann::json& j);

// The points as stored: a JSON array [[x, y], ...]; and back (an error for anything else).
std::string PointsToText(const std::vector<Eigen::Vector2d>& points);
StatusOr<std::vector<Eigen::Vector2d>> PointsFromJson(const nlohmann::json& j);

}  // namespace twinlabel
