#include "core/raster_scan.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace twinlabel::raster_internal {
namespace {

// ceil and floor for values known to be within int range; without SSE4.1 std::ceil is a library call.
inline int CeilToInt(double v) {
  const int i = static_cast<int>(v);
  return i < v ? i + 1 : i;
}
inline int FloorToInt(double v) {
  const int i = static_cast<int>(v);
  return i > v ? i - 1 : i;
}

}  // namespace

TriangleCoverage::Edge TriangleCoverage::MakeEdge(const ScreenVertex& a, const ScreenVertex& b) {
  Edge e;
  // Canonical order (lexicographic on x, y): both triangles sharing this edge evaluate the same expression.
  const bool forward = a.x < b.x || (a.x == b.x && a.y < b.y);
  const ScreenVertex& c0 = forward ? a : b;
  const ScreenVertex& c1 = forward ? b : a;
  e.ax = c0.x;
  e.ay = c0.y;
  e.dx = c1.x - c0.x;
  e.dy = c1.y - c0.y;
  e.sign = forward ? 1.0 : -1.0;
  // Direction of the edge within the counter-clockwise (y down) triangle; interior is where Eval > 0.
  const double dir_dx = e.sign * e.dx, dir_dy = e.sign * e.dy;
  // Left edge: the interior lies towards +x (Eval grows with x). Top edge: horizontal with the interior below.
  e.top_left = dir_dy < 0 || (dir_dy == 0 && dir_dx > 0);
  e.slope_x = -dir_dy;
  e.inv_dy = e.dy != 0 ? 1.0 / e.dy : 0.0;
  return e;
}

bool TriangleCoverage::Setup(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2) {
  v_[0] = v0;
  v_[1] = v1;
  v_[2] = v2;
  area2_ = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
  if (!std::isfinite(area2_) || area2_ == 0) return false;
  if (area2_ < 0) {
    std::swap(v_[1], v_[2]);
    area2_ = -area2_;
  }
  edges_[0] = MakeEdge(v_[0], v_[1]);
  edges_[1] = MakeEdge(v_[1], v_[2]);
  edges_[2] = MakeEdge(v_[2], v_[0]);
  return true;
}

bool TriangleCoverage::RowSpan(int y, int x_min, int x_max, int* lo_out, int* hi_out) const {
  int lo = x_min, hi = x_max;
  const double py = y;
  for (const Edge& e : edges_) {
    if (e.slope_x == 0) {  // horizontal: the edge function is constant along the row
      if (!e.Inside(lo, py)) return false;
      continue;
    }
    // Zero crossing of the edge function on this row, then made exact by evaluating the edge function itself.
    const double xc = e.ax + e.dx * (py - e.ay) * e.inv_dy;
    if (e.slope_x > 0) {
      int c;
      if (!(xc > lo)) {
        c = lo;
      } else if (xc > hi) {
        c = hi + 1;
      } else {
        c = CeilToInt(xc);
      }
      while (c <= hi && !e.Inside(c, py)) ++c;
      while (c > lo && e.Inside(c - 1, py)) --c;
      lo = c;
    } else {
      int c;
      if (!(xc < hi)) {
        c = hi;
      } else if (xc < lo) {
        c = lo - 1;
      } else {
        c = FloorToInt(xc);
      }
      while (c >= lo && !e.Inside(c, py)) --c;
      while (c < hi && e.Inside(c + 1, py)) ++c;
      hi = c;
    }
    if (lo > hi) return false;
  }
  *lo_out = lo;
  *hi_out = hi;
  return true;
}

size_t ScanTriangle(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2, int16_t structure,
                    int32_t face, ScanTarget* target_ptr) {
  ScanTarget& target = *target_ptr;
  const double min_x = std::min({v0.x, v1.x, v2.x}), max_x = std::max({v0.x, v1.x, v2.x});
  const double min_y = std::min({v0.y, v1.y, v2.y}), max_y = std::max({v0.y, v1.y, v2.y});
  const int width = target.width, height = target.height;
  // Also rejects NaN: every comparison with NaN is false.
  if (!(max_x >= 0 && min_x <= width - 1 && max_y >= 0 && min_y <= height - 1)) return 0;
  if (!std::isfinite(min_x) || !std::isfinite(max_x) || !std::isfinite(min_y) || !std::isfinite(max_y)) return 0;
  const int x0 = min_x <= 0 ? 0 : CeilToInt(min_x);
  const int x1 = max_x >= width - 1 ? width - 1 : FloorToInt(max_x);
  const int y0 = min_y <= 0 ? 0 : CeilToInt(min_y);
  const int y1 = max_y >= height - 1 ? height - 1 : FloorToInt(max_y);
  if (x0 > x1 || y0 > y1) return 0;

  TriangleCoverage coverage;
  if (!coverage.Setup(v0, v1, v2)) return 0;
  // w = 1/z is affine in screen coordinates: w(x, y) = w0 + dwdx (x - x0) + dwdy (y - y0).
  const ScreenVertex& a = coverage.vertex(0);
  const ScreenVertex& b = coverage.vertex(1);
  const ScreenVertex& c = coverage.vertex(2);
  const double e1x = b.x - a.x, e1y = b.y - a.y, e2x = c.x - a.x, e2y = c.y - a.y;
  const double dw1 = b.w - a.w, dw2 = c.w - a.w;
  const double inv_area2 = 1.0 / coverage.area2();
  const double dwdx = (dw1 * e2y - dw2 * e1y) * inv_area2;
  const double dwdy = (dw2 * e1x - dw1 * e2x) * inv_area2;

  size_t drawn = 0;
  int span_min_x = x1 + 1, span_max_x = x0 - 1, span_min_y = y1 + 1, span_max_y = y0 - 1;
  // Depth test and write of pixels [lo, hi] of row y.
  auto draw_span = [&](int y, int lo, int hi) {
    span_min_x = std::min(span_min_x, lo);
    span_max_x = std::max(span_max_x, hi);
    span_min_y = std::min(span_min_y, y);
    span_max_y = std::max(span_max_y, y);
    const double w_row = a.w + (y - a.y) * dwdy - a.x * dwdx;  // w at x = 0 on this row
    const size_t row = static_cast<size_t>(y) * width;
    float* inv_depth = target.inv_depth + row;
    if (target.face_id) {
      int16_t* sid = target.structure_id + row;
      int32_t* fid = target.face_id + row;
      for (int x = lo; x <= hi; ++x) {
        const float w = static_cast<float>(w_row + x * dwdx);
        if (w > inv_depth[x]) {
          inv_depth[x] = w;
          sid[x] = structure;
          fid[x] = face;
          ++drawn;
        }
      }
    } else {
      for (int x = lo; x <= hi; ++x) {
        const float w = static_cast<float>(w_row + x * dwdx);
        if (w > inv_depth[x]) {
          inv_depth[x] = w;
          ++drawn;
        }
      }
    }
  };
  if ((x1 - x0 + 1) * (y1 - y0 + 1) <= 4) {
    // Small triangles (most of a dense mesh): testing the few pixel centres directly is cheaper than spans.
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (coverage.Covers(x, y)) draw_span(y, x, x);
  } else {
    for (int y = y0; y <= y1; ++y) {
      int lo, hi;
      if (coverage.RowSpan(y, x0, x1, &lo, &hi)) draw_span(y, lo, hi);
    }
  }
  if (span_max_y >= span_min_y) {
    target.drawn_min_x = std::min(target.drawn_min_x, span_min_x);
    target.drawn_max_x = std::max(target.drawn_max_x, span_max_x);
    target.drawn_min_y = std::min(target.drawn_min_y, span_min_y);
    target.drawn_max_y = std::max(target.drawn_max_y, span_max_y);
  }
  return drawn;
}

}  // namespace twinlabel::raster_internal
