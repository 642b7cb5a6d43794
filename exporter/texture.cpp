#include "exporter/texture.h"

#include <algorithm>
#include <cmath>

namespace lumitex {

TextureSampler::TextureSampler(const Texture& t, float lod) {
  // lod counts from the source image; levels[i] is its level first_level + i.
  if (t.levels.empty()) return;  // not decoded (never sampled)
  const int first = t.first_level, last = first + int(t.levels.size()) - 1;
  if (!(lod > float(first)) || last == first) {
    a_ = level(t.levels[0], t.wrap_s, t.wrap_t);
  } else if (lod >= float(last)) {
    a_ = level(t.levels.back(), t.wrap_s, t.wrap_t);
  } else {
    const int l = int(lod);
    a_ = level(t.levels[l - first], t.wrap_s, t.wrap_t);
    f_ = lod - float(l);
    if (f_ != 0.0f) {
      b_ = level(t.levels[l - first + 1], t.wrap_s, t.wrap_t);
      two_ = true;
    }
  }
}

int TextureSampler::shorter_run(int kx, int ky, glm::vec2 from, glm::vec2 step, int count) const {
  // Along each axis of each level, the steps from the first tap coordinate to
  // the margin at the end the run moves towards (the margin taken for the
  // whole count: it only shrinks with n). Rounding may make that one too
  // many, so the result is checked, and one fewer tried, then one.
  double n = count;
  auto axis = [&](double x0, double dx, double lo, double hi, double m) {
    if (!(x0 >= lo + m && x0 <= hi - m)) n = 0;
    else if (dx > 0) n = std::min(n, std::floor((hi - m - x0) / dx) + 1);
    else if (dx < 0) n = std::min(n, std::floor((x0 - lo - m) / -dx) + 1);
  };
  for (const Level* lv : {&a_, &b_}) {
    if (lv == &b_ && !two_) break;
    const double w = lv->width, h = lv->height, cx = double(kx) * w, cy = double(ky) * h;
    axis(tap(from.x, lv->width), double(step.x) * w, cx, cx + w - 1.0, margin(count, int64_t(kx + 1) * lv->width));
    axis(tap(from.y, lv->height), double(step.y) * h, cy, cy + h - 1.0, margin(count, int64_t(ky + 1) * lv->height));
  }
  for (int k = int(n); k >= std::max(1, int(n) - 1); --k)
    if (inside(kx, ky, from, step, k)) return k;
  return n >= 1 && inside(kx, ky, from, step, 1) ? 1 : 0;
}

glm::vec4 sample_level(const TextureLevel& lv, Wrap ws, Wrap wt, glm::vec2 uv) {
  return TextureSampler::vec4_of(TextureSampler::bilinear<false>(TextureSampler::level(lv, ws, wt), uv, 0));
}

glm::vec4 sample_texture(const Texture& t, glm::vec2 uv, float lod) { return TextureSampler(t, lod)(uv); }

}  // namespace lumitex
