#include "exporter/gutter.h"

#include <cstdlib>
#include <limits>

namespace lumitex {

void fill_gutter(uint8_t* rgb, int stride, int x0, int y0, int w, int h, const std::vector<uint8_t>& filled) {
  // Two-pass nearest-seed propagation (a chamfer distance transform that carries
  // the seed's position): forward then backward raster scans. Deterministic,
  // O(w*h); seeds are kept as coordinates so no step divides.
  // Each texel keeps its seed and that seed's squared distance, so an offer
  // computes one distance, not two.
  struct Seed { int32_t x, y, d2; };  // d2 < 2^31: rectangles are at most an atlas (16384) wide
  const Seed none{std::numeric_limits<int32_t>::min(), 0, std::numeric_limits<int32_t>::max()};
  std::vector<Seed> seed(size_t(w) * h, none);
  size_t unfilled = 0;
  for (int yy = 0; yy < h; ++yy)
    for (int xx = 0; xx < w; ++xx) {
      size_t i = size_t(yy) * w + xx;
      if (filled[i]) seed[i] = {xx, yy, 0};
      else ++unfilled;
    }
  if (unfilled == 0 || unfilled == seed.size()) return;  // nothing to fill, or nothing to fill from
  // Offer the seed of texel j to texel (xx, yy) at index i: nearer wins, ties to the earlier seed.
  auto relax = [&](size_t i, int xx, int yy, size_t j) {
    const Seed& s = seed[j];
    if (s.x == none.x) return;
    Seed& cur = seed[i];
    const int32_t dx = xx - s.x, dy = yy - s.y, a = dx * dx + dy * dy;
    if (a < cur.d2 || (a == cur.d2 && (s.y < cur.y || (s.y == cur.y && s.x < cur.x)))) cur = {s.x, s.y, a};
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (int yy = 0; yy < h; ++yy)
      for (int xx = 0; xx < w; ++xx) {
        size_t i = size_t(yy) * w + xx;
        if (filled[i]) continue;
        if (xx > 0) relax(i, xx, yy, i - 1);
        if (yy > 0) {
          relax(i, xx, yy, i - w);
          if (xx > 0) relax(i, xx, yy, i - w - 1);
          if (xx + 1 < w) relax(i, xx, yy, i - w + 1);
        }
      }
    for (int yy = h - 1; yy >= 0; --yy)
      for (int xx = w - 1; xx >= 0; --xx) {
        size_t i = size_t(yy) * w + xx;
        if (filled[i]) continue;
        if (xx + 1 < w) relax(i, xx, yy, i + 1);
        if (yy + 1 < h) {
          relax(i, xx, yy, i + w);
          if (xx + 1 < w) relax(i, xx, yy, i + w + 1);
          if (xx > 0) relax(i, xx, yy, i + w - 1);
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
