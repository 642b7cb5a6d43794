#include "exporter/texture.h"

#include <algorithm>
#include <cmath>

namespace lumitex {

static inline int wrap_index(int i, int n, Wrap w) {
  switch (w) {
    case Wrap::ClampToEdge: return i < 0 ? 0 : (i >= n ? n - 1 : i);
    case Wrap::Repeat: { int m = i % n; return m < 0 ? m + n : m; }
    case Wrap::MirroredRepeat: {
      int p = 2 * n, m = i % p;
      if (m < 0) m += p;
      return m < n ? m : p - 1 - m;
    }
  }
  return 0;
}

glm::vec4 sample_level(const TextureLevel& lv, Wrap ws, Wrap wt, glm::vec2 uv) {
  // Texel centres sit at (i + 0.5) / n.
  double x = double(uv.x) * lv.width - 0.5, y = double(uv.y) * lv.height - 0.5;
  double fx = std::floor(x), fy = std::floor(y);
  // Keep huge coordinates finite before converting to int (repeat modes are periodic).
  if (std::fabs(fx) > 1e8 || std::fabs(fy) > 1e8) {
    fx = std::fmod(fx, 2.0 * lv.width);
    fy = std::fmod(fy, 2.0 * lv.height);
  }
  float tx = float(x - std::floor(x)), ty = float(y - std::floor(y));
  int x0 = int(fx), y0 = int(fy);
  int xa = wrap_index(x0, lv.width, ws), xb = wrap_index(x0 + 1, lv.width, ws);
  int ya = wrap_index(y0, lv.height, wt), yb = wrap_index(y0 + 1, lv.height, wt);
  const glm::vec4* row_a = &lv.texels[size_t(ya) * lv.width];
  const glm::vec4* row_b = &lv.texels[size_t(yb) * lv.width];
  glm::vec4 top = row_a[xa] + (row_a[xb] - row_a[xa]) * tx;
  glm::vec4 bottom = row_b[xa] + (row_b[xb] - row_b[xa]) * tx;
  return top + (bottom - top) * ty;
}

glm::vec4 sample_texture(const Texture& t, glm::vec2 uv, float lod) {
  int last = int(t.levels.size()) - 1;
  if (!(lod > 0.0f) || last == 0) return sample_level(t.levels[0], t.wrap_s, t.wrap_t, uv);
  if (lod >= float(last)) return sample_level(t.levels[last], t.wrap_s, t.wrap_t, uv);
  int l = int(lod);
  float f = lod - float(l);
  glm::vec4 a = sample_level(t.levels[l], t.wrap_s, t.wrap_t, uv);
  if (f == 0.0f) return a;
  glm::vec4 b = sample_level(t.levels[l + 1], t.wrap_s, t.wrap_t, uv);
  return a + (b - a) * f;
}

}  // namespace lumitex
