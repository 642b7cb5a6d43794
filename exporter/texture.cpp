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

// floor() for values well inside int's range, without a libm call.
static inline int ifloor(float x) {
  int i = int(x);
  return i - (x < float(i));
}

// Indices of the two taps i and i+1 along one axis.
static inline void wrap_pair(int i, int n, Wrap w, int* a, int* b) {
  if (w == Wrap::Repeat) {
    int m = unsigned(i) < unsigned(n) ? i : wrap_index(i, n, w);
    *a = m;
    *b = m + 1 == n ? 0 : m + 1;
  } else if (w == Wrap::ClampToEdge) {
    *a = i < 0 ? 0 : (i >= n ? n - 1 : i);
    *b = i + 1 < 0 ? 0 : (i + 1 >= n ? n - 1 : i + 1);
  } else {
    *a = wrap_index(i, n, w);
    *b = wrap_index(i + 1, n, w);
  }
}

glm::vec4 sample_level(const TextureLevel& lv, Wrap ws, Wrap wt, glm::vec2 uv) {
  // Texel centres sit at (i + 0.5) / n. Repeat modes are periodic, so far-away
  // coordinates are brought near the texture first (keeps float precision and
  // the int conversion in range); clamping needs no such care.
  float u = uv.x, v = uv.y;
  if (!(std::fabs(u) < 1e4f)) u = ws == Wrap::ClampToEdge ? std::clamp(u, -1.0f, 2.0f) : u - 2.0f * std::floor(0.5f * u);
  if (!(std::fabs(v) < 1e4f)) v = wt == Wrap::ClampToEdge ? std::clamp(v, -1.0f, 2.0f) : v - 2.0f * std::floor(0.5f * v);
  float x = u * float(lv.width) - 0.5f, y = v * float(lv.height) - 0.5f;
  int x0 = ifloor(x), y0 = ifloor(y);
  float tx = x - float(x0), ty = y - float(y0);
  int xa, xb, ya, yb;
  wrap_pair(x0, lv.width, ws, &xa, &xb);
  wrap_pair(y0, lv.height, wt, &ya, &yb);
  const glm::vec4* row_a = &lv.texels[size_t(ya) * lv.width];
  const glm::vec4* row_b = &lv.texels[size_t(yb) * lv.width];
  glm::vec4 top = row_a[xa] + (row_a[xb] - row_a[xa]) * tx;
  glm::vec4 bottom = row_b[xa] + (row_b[xb] - row_b[xa]) * tx;
  return top + (bottom - top) * ty;
}

glm::vec4 sample_texture(const Texture& t, glm::vec2 uv, float lod) {
  // lod counts from the source image; levels[i] is its level first_level + i.
  const int first = t.first_level, last = first + int(t.levels.size()) - 1;
  if (!(lod > float(first)) || last == first) return sample_level(t.levels[0], t.wrap_s, t.wrap_t, uv);
  if (lod >= float(last)) return sample_level(t.levels.back(), t.wrap_s, t.wrap_t, uv);
  int l = int(lod);
  float f = lod - float(l);
  glm::vec4 a = sample_level(t.levels[l - first], t.wrap_s, t.wrap_t, uv);
  if (f == 0.0f) return a;
  glm::vec4 b = sample_level(t.levels[l - first + 1], t.wrap_s, t.wrap_t, uv);
  return a + (b - a) * f;
}

}  // namespace lumitex
