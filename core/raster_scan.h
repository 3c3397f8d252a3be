#pragma once
// Internal to the CPU rasterizer (core/rasterizer.cpp, core/raster_scan.cpp): exact scan conversion of one
// screen-space triangle into an inverse-depth buffer. Not part of the public API.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace twinlabel::raster_internal {

// A vertex after projection: pixel coordinates (pixel centres at integers) and w = 1 / z (1/mm).
struct ScreenVertex {
  double x = 0, y = 0, w = 0;
};

// Buffers written by ScanTriangle, row-major width * height. inv_depth starts at 0 (nothing drawn);
// structure_id and face_id may be null (depth-only rendering).
struct ScanTarget {
  int width = 0;
  int height = 0;
  float* inv_depth = nullptr;
  int16_t* structure_id = nullptr;
  int32_t* face_id = nullptr;
  // Bounding box of the pixels scanned so far (inclusive; empty while min > max), updated by ScanTriangle.
  int drawn_min_x = 1 << 30, drawn_max_x = -1, drawn_min_y = 1 << 30, drawn_max_y = -1;
};

// Pixel-centre coverage test of a triangle, exact for the double-precision edge functions it evaluates:
// a pixel is covered when it is strictly inside, or on a top or left edge. A shared edge evaluates to exactly
// opposite values in its two triangles, so it is drawn by exactly one of them. Orientation does not matter.
class TriangleCoverage {
 public:
  // False when the triangle is degenerate (zero or non-finite area).
  bool Setup(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2);
  bool Covers(double x, double y) const {
    return edges_[0].Inside(x, y) && edges_[1].Inside(x, y) && edges_[2].Inside(x, y);
  }
  // The covered pixels of row y within [x_min, x_max] are [*lo, *hi]; false when none.
  bool RowSpan(int y, int x_min, int x_max, int* lo, int* hi) const;

  // Vertices in counter-clockwise order on screen (y down) and twice the (positive) screen area.
  const ScreenVertex& vertex(int i) const { return v_[i]; }
  double area2() const { return area2_; }

 private:
  struct Edge {
    // Canonical start point and direction (independent of the edge's direction in the triangle), and the sign
    // that turns the canonical value into the triangle's (positive inside).
    double ax, ay, dx, dy, sign, inv_dy;
    bool top_left;
    // x-slope of the oriented edge function: > 0 for a left edge (bounds the span from below).
    double slope_x;
    double Eval(double px, double py) const { return sign * (dx * (py - ay) - dy * (px - ax)); }
    bool Inside(double px, double py) const {
      const double e = Eval(px, py);
      return e > 0 || (e == 0 && top_left);
    }
  };
  static Edge MakeEdge(const ScreenVertex& a, const ScreenVertex& b);

  ScreenVertex v_[3];
  Edge edges_[3];
  double area2_ = 0;
};

// Draws a triangle with a depth test on w (larger w = nearer; equal w keeps what is there). Returns the number
// of pixels that passed the depth test.
size_t ScanTriangle(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2, int16_t structure,
                    int32_t face, ScanTarget* target);

}  // namespace twinlabel::raster_internal
