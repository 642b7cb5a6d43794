// Texture sampling as a glTF viewer does it: bilinear within a level, linear
// between levels (trilinear), with the sampler's wrap modes.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/glm.hpp>

#include "exporter/scene.h"

namespace lumitex {

// uv in glTF convention ((0,0) is the image's top-left corner); lod 0 is the full
// image, each step halves it; lod is clamped to the chain.
glm::vec4 sample_texture(const Texture& texture, glm::vec2 uv, float lod);

// Bilinear lookup in one level.
glm::vec4 sample_level(const TextureLevel& level, Wrap wrap_s, Wrap wrap_t, glm::vec2 uv);

// sample_texture with its level of detail fixed: the one or two levels and the
// blend between them are chosen once (a triangle's footprint sets one lod for
// all its texels), and each lookup is inline. The same floats as
// sample_texture(texture, uv, lod) for every uv.
class TextureSampler {
public:
  TextureSampler() = default;
  TextureSampler(const Texture& texture, float lod);
  glm::vec4 operator()(glm::vec2 uv) const { return sample<false>(uv); }
  // True when the n uvs from, from + step, ... (each the last plus step, in
  // floats) read taps inside every level: no wrap applies to them, and
  // inside(uv) gives the same floats as (*this)(uv) for each.
  bool inside(glm::vec2 from, glm::vec2 step, int n) const {
    const glm::vec2 to = from + float(n - 1) * step;
    return inside(a_, from, to, n) && (!two_ || inside(b_, from, to, n));
  }
  glm::vec4 inside(glm::vec2 uv) const { return sample<true>(uv); }
  // The same four floats, in the vector register they are computed in (for
  // the bake's loops, which go on in lanes).
  typedef float Lanes __attribute__((vector_size(16)));
  Lanes lanes(glm::vec2 uv) const { return sample_lanes<false>(uv); }
  Lanes lanes_inside(glm::vec2 uv) const { return sample_lanes<true>(uv); }

private:
  struct Level {
    const glm::vec4* texels = nullptr;
    int width = 0, height = 0;
    Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
  };
  static Level level(const TextureLevel& lv, Wrap ws, Wrap wt) { return {lv.texels.data(), lv.width, lv.height, ws, wt}; }
  // Lanes: four floats in one vector register (SSE on x86-64, NEON on ARM):
  // each lane does what glm's vec4 operators do to one component, so the
  // floats are glm's, in a vector instruction where glm's code has four
  // scalar ones.
  static glm::vec4 vec4_of(Lanes v) {
    glm::vec4 out;
    std::memcpy(&out, &v, sizeof out);
    return out;
  }
  template <bool kInside>
  Lanes sample_lanes(glm::vec2 uv) const {
    Lanes v = bilinear<kInside>(a_, uv);
    if (two_) {
      const Lanes b = bilinear<kInside>(b_, uv);
      v = v + (b - v) * f_;
    }
    return v;
  }
  template <bool kInside>
  glm::vec4 sample(glm::vec2 uv) const { return vec4_of(sample_lanes<kInside>(uv)); }
  // kInside: the caller knows the taps lie inside the level (inside() below),
  // so no coordinate is brought near the texture and no tap wrapped.
  template <bool kInside>
  static Lanes bilinear(const Level& lv, glm::vec2 uv);
  // x = u w - 0.5 (the tap coordinate bilinear() works out) within [0, w - 1)
  // by a margin at both ends of the segment, and the same for v. The steps
  // are monotonic, so the uvs between stay between the ends but for the
  // rounding of n additions: below n 2^-25 in a uv under 1, so below
  // n w 2^-25 texels. The margin is a texel more than twice that.
  static bool inside(const Level& lv, glm::vec2 from, glm::vec2 to, int n) {
    const float w = float(lv.width), h = float(lv.height);
    const float mx = 1.0f + float(n) * w * 0x1p-24f, my = 1.0f + float(n) * h * 0x1p-24f;
    const float x0 = from.x * w - 0.5f, x1 = to.x * w - 0.5f, y0 = from.y * h - 0.5f, y1 = to.y * h - 0.5f;
    return std::min(x0, x1) >= mx && std::max(x0, x1) <= w - 1.0f - mx && std::min(y0, y1) >= my &&
           std::max(y0, y1) <= h - 1.0f - my;
  }
  friend glm::vec4 sample_level(const TextureLevel& level, Wrap wrap_s, Wrap wrap_t, glm::vec2 uv);

  Level a_, b_;
  bool two_ = false;
  float f_ = 0.0f;
};

namespace texture_detail {

inline int wrap_index(int i, int n, Wrap w) {
  switch (w) {
    case Wrap::ClampToEdge: return i < 0 ? 0 : (i >= n ? n - 1 : i);
    case Wrap::Repeat: {
      // The texture and the copies next to it without a division (uv in
      // [1, 2), as a texture repeated twice across a face has it, or [-1, 0)).
      if (unsigned(i) < unsigned(n)) return i;
      if (unsigned(i - n) < unsigned(n)) return i - n;
      if (unsigned(i + n) < unsigned(n)) return i + n;
      const int m = i % n;
      return m < 0 ? m + n : m;
    }
    case Wrap::MirroredRepeat: {
      int p = 2 * n, m = i % p;
      if (m < 0) m += p;
      return m < n ? m : p - 1 - m;
    }
  }
  return 0;
}

// floor() for values well inside int's range, without a libm call.
inline int ifloor(float x) {
  int i = int(x);
  return i - (x < float(i));
}

// Indices of the two taps i and i+1 along one axis.
inline void wrap_pair(int i, int n, Wrap w, int* a, int* b) {
  if (w == Wrap::Repeat) {
    const int m = wrap_index(i, n, w);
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

}  // namespace texture_detail

// Always inlined: GCC otherwise keeps it a call per texel (9 % more instructions
// in `lumitex_bench kernel` at 50 texels/m, counted by callgrind).
template <bool kInside>
[[gnu::always_inline]] inline TextureSampler::Lanes TextureSampler::bilinear(const Level& lv, glm::vec2 uv) {
  using namespace texture_detail;
  // Texel centres sit at (i + 0.5) / n. Repeat modes are periodic, so far-away
  // coordinates are brought near the texture first (keeps float precision and
  // the int conversion in range); clamping needs no such care.
  float u = uv.x, v = uv.y;
  if (!kInside && !(std::fabs(u) < 1e4f))
    u = lv.wrap_s == Wrap::ClampToEdge ? std::clamp(u, -1.0f, 2.0f) : u - 2.0f * std::floor(0.5f * u);
  if (!kInside && !(std::fabs(v) < 1e4f))
    v = lv.wrap_t == Wrap::ClampToEdge ? std::clamp(v, -1.0f, 2.0f) : v - 2.0f * std::floor(0.5f * v);
  float x = u * float(lv.width) - 0.5f, y = v * float(lv.height) - 0.5f;
  int x0 = kInside ? int(x) : ifloor(x), y0 = kInside ? int(y) : ifloor(y);  // inside: x, y >= 1
  float tx = x - float(x0), ty = y - float(y0);
  int xa = x0, xb = x0 + 1, ya = y0, yb = y0 + 1;
  if (!kInside) {
    wrap_pair(x0, lv.width, lv.wrap_s, &xa, &xb);
    wrap_pair(y0, lv.height, lv.wrap_t, &ya, &yb);
  }
  const glm::vec4* row_a = lv.texels + size_t(ya) * lv.width;
  const glm::vec4* row_b = lv.texels + size_t(yb) * lv.width;
  static_assert(sizeof(glm::vec4) == sizeof(Lanes));
  Lanes aa, ab, ba, bb;
  std::memcpy(&aa, row_a + xa, sizeof aa);
  std::memcpy(&ab, row_a + xb, sizeof ab);
  std::memcpy(&ba, row_b + xa, sizeof ba);
  std::memcpy(&bb, row_b + xb, sizeof bb);
  const Lanes top = aa + (ab - aa) * tx;
  const Lanes bottom = ba + (bb - ba) * tx;
  return top + (bottom - top) * ty;
}

}  // namespace lumitex
