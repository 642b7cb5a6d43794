#include "exporter/gutter.h"

#include <cstdlib>
#include <limits>

namespace lumitex {

void fill_gutter(uint8_t* rgb, int stride, int x0, int y0, int w, int h, const std::vector<uint8_t>& filled) {
  // Two-pass nearest-seed propagation (a chamfer distance transform that carries
  // the seed's position): forward then backward raster scans. Deterministic,
  // O(w*h); seeds are kept as coordinates so no step divides.
  struct Seed { int32_t x, y; };
  const Seed none{std::numeric_limits<int32_t>::min(), 0};
  std::vector<Seed> seed(size_t(w) * h, none);
  size_t unfilled = 0;
  for (int yy = 0; yy < h; ++yy)
    for (int xx = 0; xx < w; ++xx) {
      size_t i = size_t(yy) * w + xx;
      if (filled[i]) seed[i] = {xx, yy};
      else ++unfilled;
    }
  if (unfilled == 0 || unfilled == seed.size()) return;  // nothing to fill, or nothing to fill from
  auto d2 = [](const Seed& s, int xx, int yy) {
    int64_t dx = xx - s.x, dy = yy - s.y;
    return dx * dx + dy * dy;
  };
  // Offer seed `s` to texel (xx, yy) at index i: nearer wins, ties to the earlier seed.
  auto relax = [&](size_t i, int xx, int yy, const Seed& s) {
    if (s.x == none.x) return;
    Seed& cur = seed[i];
    if (cur.x == none.x) { cur = s; return; }
    int64_t a = d2(s, xx, yy), b = d2(cur, xx, yy);
    if (a < b || (a == b && (s.y < cur.y || (s.y == cur.y && s.x < cur.x)))) cur = s;
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (int yy = 0; yy < h; ++yy)
      for (int xx = 0; xx < w; ++xx) {
        size_t i = size_t(yy) * w + xx;
        if (filled[i]) continue;
        if (xx > 0) relax(i, xx, yy, seed[i - 1]);
        if (yy > 0) {
          relax(i, xx, yy, seed[i - w]);
          if (xx > 0) relax(i, xx, yy, seed[i - w - 1]);
          if (xx + 1 < w) relax(i, xx, yy, seed[i - w + 1]);
        }
      }
    for (int yy = h - 1; yy >= 0; --yy)
      for (int xx = w - 1; xx >= 0; --xx) {
        size_t i = size_t(yy) * w + xx;
        if (filled[i]) continue;
        if (xx + 1 < w) relax(i, xx, yy, seed[i + 1]);
        if (yy + 1 < h) {
          relax(i, xx, yy, seed[i + w]);
          if (xx + 1 < w) relax(i, xx, yy, seed[i + w + 1]);
          if (xx > 0) relax(i, xx, yy, seed[i + w - 1]);
        }
      }
  }
  for (int yy = 0; yy < h; ++yy)
    for (int xx = 0; xx < w; ++xx) {
      size_t i = size_t(yy) * w + xx;
      if (filled[i] || seed[i].x == none.x) continue;
      const uint8_t* src = rgb + (size_t(y0 + seed[i].y) * stride + x0 + seed[i].x) * 3;
      uint8_t* dst = rgb + (size_t(y0 + yy) * stride + x0 + xx) * 3;
      dst[0] = src[0]; dst[1] = src[1]; dst[2] = src[2];
    }
}

}  // namespace lumitex
