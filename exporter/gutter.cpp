#include "exporter/gutter.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "exporter/scratch.h"

namespace lumitex {

namespace {

// Per-thread buffers, kept between charts so a chart allocates nothing (up to
// kKeptChartTexels: a larger chart's go back when it is done).
struct GutterScratch {
  std::vector<int32_t> near_row;  // w*h: the row of the nearest baked texel in the texel's column
  std::vector<int32_t> below;     // w: the nearest baked row at or below, during the upward scan
  std::vector<int32_t> hull;      // w: the lower envelope's columns, left to right
  std::vector<int64_t> hull_f;    // w: and their c^2 + g^2
};

constexpr int32_t kNoneAbove = -(1 << 29), kNoneBelow = 1 << 29;  // far enough to lose any comparison

// One row of step 1 each way; separate functions so the pointers are known not
// to alias and GCC vectorizes the loops.
void scan_down(const uint8_t* __restrict f, const int32_t* __restrict up, int32_t* __restrict row, int w, int32_t y) {
  for (int x = 0; x < w; ++x) {
    const int32_t u = up[x];  // read unconditionally, so the select vectorizes
    row[x] = f[x] ? y : u;
  }
}

void scan_up(const uint8_t* __restrict f, int32_t* __restrict below, int32_t* __restrict row, int w, int32_t y) {
  for (int x = 0; x < w; ++x) {
    const int32_t b = f[x] ? y : below[x], r = row[x];
    below[x] = b;
    row[x] = y - r <= b - y ? r : b;
  }
}

}  // namespace

void fill_gutter(uint8_t* rgb, int stride, int x0, int y0, int w, int h, const std::vector<uint8_t>& filled) {
  // An exact Euclidean distance transform that carries the nearest seed
  // (Felzenszwalb & Huttenlocher's separable one, in integers):
  //  1. down each column, the nearest baked row in that column;
  //  2. along each row, the lower envelope of the parabolas (x - c)^2 + g_c^2
  //     over the columns c that hold a baked texel, g_c being step 1's distance.
  // The envelope's breakpoints are compared as fractions, so no step divides and
  // the result is exact. Ties go to the seed in the smaller column, then the
  // smaller row. Step 1 is O(w*h), step 2 O(h + the unfilled texels); deterministic.
  // Each unfilled texel takes its seed's RGB.
  const size_t n = size_t(w) * size_t(h);
  if (n == 0 || !std::memchr(filled.data(), 0, n)) return;  // nothing to fill
  thread_local GutterScratch s;
  s.near_row.resize(n);
  s.below.assign(size_t(w), kNoneBelow);
  s.hull.resize(size_t(w));
  s.hull_f.resize(size_t(w));
  int32_t* nearest = s.near_row.data();
  int32_t* below = s.below.data();
  // 1. Downward, the nearest baked row above (or at); then upward, the nearest
  //    below, keeping the nearer of the two (ties upward).
  for (int x = 0; x < w; ++x) nearest[x] = filled[size_t(x)] ? 0 : kNoneAbove;
  for (int y = 1; y < h; ++y) scan_down(&filled[size_t(y) * w], nearest + size_t(y - 1) * w, nearest + size_t(y) * w, w, y);
  for (int y = h - 1; y >= 0; --y) scan_up(&filled[size_t(y) * w], below, nearest + size_t(y) * w, w, y);
  // Nothing to fill from: after the upward scan, below[] holds each column's
  // topmost baked texel, and no column has one.
  if (std::all_of(below, below + w, [](int32_t b) { return b == kNoneBelow; })) {
    if (n > kKeptChartTexels) s = GutterScratch();
    return;
  }
  int32_t* hull = s.hull.data();
  int64_t* hull_f = s.hull_f.data();
  // 2. Row by row, each run of unfilled texels [a, b) from the lower envelope of
  //    the columns' parabolas. Only the columns from the baked texel left of the
  //    run to the one right of it can win: any column beyond is farther in x
  //    than that baked texel, which is at distance 0 in y.
  for (int y = 0; y < h; ++y) {
    const uint8_t* f = &filled[size_t(y) * w];
    const int32_t* row = nearest + size_t(y) * w;
    uint8_t* line = rgb + (size_t(y0 + y) * stride + size_t(x0)) * 3;
    for (int a = 0; a < w;) {
      const void* empty = std::memchr(f + a, 0, size_t(w - a));  // the next unfilled texel
      if (!empty) break;
      a = int(static_cast<const uint8_t*>(empty) - f);
      int b = a + 1;
      while (b < w && !f[b]) ++b;
      const int lo = a > 0 ? a - 1 : 0, hi = b < w ? b : w - 1;
      int k = -1;
      for (int q = lo; q <= hi; ++q) {
        if (below[q] == kNoneBelow) continue;  // after the upward scan: the column's topmost seed, if any
        const int64_t g = y - row[q], fq = int64_t(q) * q + g * g;
        // Parabola q meets the top one, v, at (fq - fv) / 2(q - v); v is hidden
        // when that is at or left of where v met the one before it, u.
        while (k > 0) {
          const int64_t v = hull[k], u = hull[k - 1], fv = hull_f[k], fu = hull_f[k - 1];
          if ((fq - fv) * (v - u) > (fv - fu) * (q - v)) break;
          --k;
        }
        ++k;
        hull[k] = q;
        hull_f[k] = fq;
      }
      const int m = k + 1;
      k = 0;
      for (int x = a; x < b; ++x) {
        // Move right while the next parabola is strictly lower here (ties stay left).
        while (k + 1 < m && hull_f[k + 1] - hull_f[k] < 2 * int64_t(x) * (hull[k + 1] - hull[k])) ++k;
        const int32_t sx = hull[k], sy = row[sx];
        const uint8_t* src = rgb + (size_t(y0 + sy) * stride + size_t(x0 + sx)) * 3;
        uint8_t* dst = line + size_t(x) * 3;
        dst[0] = src[0]; dst[1] = src[1]; dst[2] = src[2];
      }
      a = b;
    }
  }
  if (n > kKeptChartTexels) s = GutterScratch();
}

}  // namespace lumitex
