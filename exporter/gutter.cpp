#include "exporter/gutter.h"

#include <cstdlib>
#include <limits>

namespace lumitex {

void fill_gutter(uint8_t* rgb, int stride, int x0, int y0, int w, int h, const std::vector<uint8_t>& filled) {
  // Two-pass nearest-seed propagation (a chamfer distance transform that carries
  // the seed's position): forward then backward raster scans. Deterministic, O(w*h).
  const int32_t none = -1;
  std::vector<int32_t> seed(size_t(w) * h, none);
  bool any = false;
  for (int i = 0; i < w * h; ++i)
    if (filled[i]) { seed[i] = i; any = true; }
  if (!any) return;
  auto dist2 = [&](int i, int s) {
    int dx = i % w - s % w, dy = i / w - s / w;
    return int64_t(dx) * dx + int64_t(dy) * dy;
  };
  auto relax = [&](int i, int j) {  // offer j's seed to i
    int32_t s = seed[j];
    if (s == none) return;
    if (seed[i] == none || dist2(i, s) < dist2(i, seed[i]) || (dist2(i, s) == dist2(i, seed[i]) && s < seed[i]))
      seed[i] = s;
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (int yy = 0; yy < h; ++yy)
      for (int xx = 0; xx < w; ++xx) {
        int i = yy * w + xx;
        if (filled[i]) continue;
        if (xx > 0) relax(i, i - 1);
        if (yy > 0) {
          relax(i, i - w);
          if (xx > 0) relax(i, i - w - 1);
          if (xx + 1 < w) relax(i, i - w + 1);
        }
      }
    for (int yy = h - 1; yy >= 0; --yy)
      for (int xx = w - 1; xx >= 0; --xx) {
        int i = yy * w + xx;
        if (filled[i]) continue;
        if (xx + 1 < w) relax(i, i + 1);
        if (yy + 1 < h) {
          relax(i, i + w);
          if (xx + 1 < w) relax(i, i + w + 1);
          if (xx > 0) relax(i, i + w - 1);
        }
      }
  }
  for (int i = 0; i < w * h; ++i) {
    if (filled[i] || seed[i] == none) continue;
    const uint8_t* src = rgb + (size_t(y0 + seed[i] / w) * stride + x0 + seed[i] % w) * 3;
    uint8_t* dst = rgb + (size_t(y0 + i / w) * stride + x0 + i % w) * 3;
    dst[0] = src[0]; dst[1] = src[1]; dst[2] = src[2];
  }
}

}  // namespace lumitex
