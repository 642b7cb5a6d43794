// Implementation of rasterize(); included by raster.h (a template, for inlining
// the per-row callback into the bake loop).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>

namespace lumitex {

namespace raster_detail {

inline int64_t floor_div(int64_t a, int64_t b) {  // b > 0
  int64_t q = a / b;
  return (a % b != 0 && (a < 0)) ? q - 1 : q;
}
inline int64_t ceil_div(int64_t a, int64_t b) { return -floor_div(-a, b); }

// floor() and ceil() of a double well inside int64's range, as integers
// (without SSE4.1's rounding instruction, std::floor is a longer sequence).
inline int64_t floor_int(double x) {
  const int64_t i = int64_t(x);  // towards zero
  return i - (x < double(i));
}
inline int64_t ceil_int(double x) {
  const int64_t i = int64_t(x);
  return i + (x > double(i));
}

// Edge from a to b, oriented so the interior is where E > 0:
// E(p) = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x).
struct Edge {
  int64_t ax, ay, dx, dy;
  int64_t bias;  // 0 if points exactly on the edge belong to this triangle, else 1
};

inline Edge make_edge(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
  Edge e{ax, ay, bx - ax, by - ay, 0};
  // The tie rule: an edge owns its points if it runs upward, or exactly
  // horizontally to the right. The same edge seen from the neighbouring triangle
  // runs the other way, so exactly one of the two owns every point on it.
  bool owns = e.dy < 0 || (e.dy == 0 && e.dx > 0);
  e.bias = owns ? 0 : 1;
  return e;
}

}  // namespace raster_detail

inline int64_t snap_to_subpixel(double texels) { return int64_t(std::llround(texels * double(kSubpixel))); }

inline int64_t doubled_area(const FixedTriangle& t) {
  return (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
}

template <class F>
void rasterize(const FixedTriangle& tri, int width, int height, F&& row) {
  using namespace raster_detail;
  int64_t area = doubled_area(tri);
  if (area == 0) return;
  // Orient so the interior is on the positive side of every edge.
  int i1 = 1, i2 = 2;
  if (area < 0) std::swap(i1, i2);
  const int64_t X[3] = {tri.x[0], tri.x[i1], tri.x[i2]}, Y[3] = {tri.y[0], tri.y[i1], tri.y[i2]};
  Edge e[3] = {make_edge(X[0], Y[0], X[1], Y[1]), make_edge(X[1], Y[1], X[2], Y[2]), make_edge(X[2], Y[2], X[0], Y[0])};

  int64_t ymin = std::min({Y[0], Y[1], Y[2]}), ymax = std::max({Y[0], Y[1], Y[2]});
  // Rows whose open strip (j, j+1) meets the triangle.
  int row0 = int(std::max<int64_t>(0, floor_div(ymin, kSubpixel)));
  int row1 = int(std::min<int64_t>(height, ceil_div(ymax, kSubpixel)));
  // The least and greatest x where the edges cross the line y = yc, strictly
  // between their ends (none: lo = 1e300, hi = -1e300, so lo > hi).
  struct Crossings { double lo, hi; };
  auto crossings = [&](int64_t yc) {
    Crossings c{1e300, -1e300};
    for (int k = 0; k < 3; ++k) {
      const int n = (k + 1) % 3;
      const int64_t ya = Y[k], yb = Y[n];
      if ((yc - ya) * (yc - yb) < 0) {  // never for a horizontal edge
        double t = double(yc - ya) / double(yb - ya);
        double xc = double(X[k]) + t * double(X[n] - X[k]);
        c.lo = std::min(c.lo, xc);
        c.hi = std::max(c.hi, xc);
      }
    }
    return c;
  };
  Crossings top = crossings(int64_t(row0) * kSubpixel);
  for (int j = row0; j < row1; ++j) {
    RowSpans s{j, 0, 0, 0, 0};
    // Texel centres of this row: y = j + 1/2; inside where every E >= bias.
    const int64_t cy = int64_t(j) * kSubpixel + kSubpixel / 2;
    int64_t lo = std::numeric_limits<int64_t>::min() / 4, hi = std::numeric_limits<int64_t>::max() / 4;
    bool empty = false;
    for (const Edge& ed : e) {
      // E(x) = dx*(cy - ay) - dy*(x - ax) >= bias, x the centre's fixed-point coordinate.
      int64_t c = ed.dx * (cy - ed.ay) + ed.dy * ed.ax - ed.bias;  // E(x) - bias = c - dy*x
      if (ed.dy == 0) {
        if (c < 0) empty = true;
      } else if (ed.dy < 0) {
        // c + |dy| x >= 0  ->  x >= -c / |dy|
        lo = std::max(lo, ceil_div(-c, -ed.dy));
      } else {
        // c - dy x >= 0    ->  x <= c / dy
        hi = std::min(hi, floor_div(c, ed.dy));
      }
    }
    if (!empty && lo <= hi) {
      // Centre of texel i is i*S + S/2: i >= (lo - S/2)/S, i <= (hi - S/2)/S.
      int64_t i0 = ceil_div(lo - kSubpixel / 2, kSubpixel), i1x = floor_div(hi - kSubpixel / 2, kSubpixel);
      i0 = std::max<int64_t>(i0, 0);
      i1x = std::min<int64_t>(i1x, width - 1);
      if (i0 <= i1x) { s.own_begin = int(i0); s.own_end = int(i1x + 1); }
    }
    // Texels whose square meets the triangle: its x-range within the strip
    // [j, j+1], from the vertices inside the strip and the edges' crossings
    // of its top and bottom (the top's are the row above's bottom ones).
    const int64_t y0 = int64_t(j) * kSubpixel, y1 = y0 + kSubpixel;
    double xl = top.lo, xr = top.hi;
    for (int k = 0; k < 3; ++k)
      if (Y[k] >= y0 && Y[k] <= y1) { xl = std::min(xl, double(X[k])); xr = std::max(xr, double(X[k])); }
    const Crossings bottom = crossings(y1);
    xl = std::min(xl, bottom.lo);
    xr = std::max(xr, bottom.hi);
    top = bottom;
    if (xl <= xr) {
      // Texel i's square is (i*S, (i+1)*S); touched if it overlaps [xl, xr] with
      // positive length, or holds a point of a triangle that is a vertical sliver.
      int64_t fl = floor_int(xl / double(kSubpixel)), fr = ceil_int(xr / double(kSubpixel)) - 1;
      if (xr == xl) fr = fl;
      int64_t t0 = std::max<int64_t>(0, fl), t1 = std::min<int64_t>(width - 1, fr);
      if (t0 <= t1) { s.touch_begin = int(t0); s.touch_end = int(t1 + 1); }
    }
    if (s.own_begin < s.own_end) {
      // Owned centres are inside the triangle, hence touched.
      s.touch_begin = std::min(s.touch_begin == s.touch_end ? s.own_begin : s.touch_begin, s.own_begin);
      s.touch_end = std::max(s.touch_end, s.own_end);
    }
    if (s.touch_begin < s.touch_end) row(s);
  }
}

}  // namespace lumitex
