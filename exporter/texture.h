// Texture sampling as a glTF viewer does it: bilinear within a level, linear
// between levels (trilinear), with the sampler's wrap modes.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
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
  // Where a run of lookups reads one copy of the texture: the texel offsets of
  // that copy in each level (0 for the texture itself).
  struct Tile {
    ptrdiff_t a = 0, b = 0;
  };
  // The number n <= count of uvs from, from + step, ... (each the last plus
  // step, in floats, as the bake steps them) that read taps inside one copy of
  // the texture in every level: the texture itself (uv in [0, 1)), or, along an
  // axis that repeats, the copy at a whole offset k >= 0 (uv in [k, k + 1): a
  // texture tiled across a face). For each of them lanes_in(uv, *tile) gives the
  // same floats as lanes(uv), without a wrap. 0 when the first uv is not
  // inside a copy (near its edge, outside a clamped texture, or below 0).
  int inside_run(glm::vec2 from, glm::vec2 step, int count, Tile* tile) const {
    if (!(from.x >= 0.0f && from.y >= 0.0f && from.x < float(kMaxCopy) && from.y < float(kMaxCopy))) return 0;
    const int kx = int(from.x), ky = int(from.y);
    if ((kx && a_.wrap_s != Wrap::Repeat) || (ky && a_.wrap_t != Wrap::Repeat)) return 0;
    // A first uv whose taps leave the copy starts no run: told in floats here,
    // before the exact tests (a texel near a chart's rim, 7.5 % of the paper
    // scene's, went through both of them, divisions included, for a 0).
    if (!first_inside(a_, kx, ky, from) || (two_ && !first_inside(b_, kx, ky, from))) return 0;
    const int n = inside(kx, ky, from, step, count) ? count : shorter_run(kx, ky, from, step, count);
    if (n) *tile = {copy_offset(a_, kx, ky), two_ ? copy_offset(b_, kx, ky) : 0};
    return n;
  }
  // The four floats of (*this)(uv), in the vector register they are computed
  // in (for the bake's loops, which go on in lanes); lanes_in gives the same
  // for a uv of a run that inside_run gave `tile` for, without the wrap.
  typedef float Lanes __attribute__((vector_size(16)));
  Lanes lanes(glm::vec2 uv) const { return sample_lanes<false>(uv, {}); }
  Lanes lanes_in(glm::vec2 uv, const Tile& tile) const { return sample_lanes<true>(uv, tile); }
  // lanes_in at four uvs of one run, out[k] for (u[k], v[k]): the same floats,
  // with the four texels' tap coordinates worked out in one vector each.
  void lanes_in4(const float* u, const float* v, const Tile& tile, Lanes* out) const {
    bilinear4(a_, u, v, tile.a, out);
    if (two_) {
      Lanes b[4];
      bilinear4(b_, u, v, tile.b, b);
      for (int k = 0; k < 4; ++k) out[k] = out[k] + (b[k] - out[k]) * f_;
    }
  }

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
  Lanes sample_lanes(glm::vec2 uv, const Tile& tile) const {
    Lanes v = bilinear<kInside>(a_, uv, tile.a);
    if (two_) {
      const Lanes b = bilinear<kInside>(b_, uv, tile.b);
      v = v + (b - v) * f_;
    }
    return v;
  }
  template <bool kInside>
  glm::vec4 sample(glm::vec2 uv) const { return vec4_of(sample_lanes<kInside>(uv, {})); }
  // kInside: the caller knows the taps lie inside one copy of the level
  // (inside_run above), so no coordinate is brought near the texture and no
  // tap wrapped; `shift` is the copy's offset, in texels.
  template <bool kInside>
  static Lanes bilinear(const Level& lv, glm::vec2 uv, ptrdiff_t shift);
  // bilinear<true> at four uvs of the copy `shift`.
  static void bilinear4(const Level& lv, const float* u, const float* v, ptrdiff_t shift, Lanes* out);
  // The blend of a tap's four texels (row a's two by tx, row b's two, then the
  // rows by ty), the one bilinear() and bilinear4() make.
  [[gnu::always_inline]] static Lanes blend(const glm::vec4* a0, const glm::vec4* a1, const glm::vec4* b0, const glm::vec4* b1, float tx, float ty) {
    Lanes aa, ab, ba, bb;
    std::memcpy(&aa, a0, sizeof aa);
    std::memcpy(&ab, a1, sizeof ab);
    std::memcpy(&ba, b0, sizeof ba);
    std::memcpy(&bb, b1, sizeof bb);
    const Lanes top = aa + (ab - aa) * tx;
    const Lanes bottom = ba + (bb - ba) * tx;
    return top + (bottom - top) * ty;
  }
  // The copies inside_run takes: below this uv, and within 2^20 texels of the
  // level's origin, so the uvs need no bringing near (bilinear) and the tap
  // coordinates keep a precision far below the margin.
  static constexpr int kMaxCopy = 9999, kMaxCopyTexels = 1 << 20;
  static ptrdiff_t copy_offset(const Level& lv, int kx, int ky) {
    return ptrdiff_t(ky) * lv.height * lv.width + ptrdiff_t(kx) * lv.width;
  }
  bool inside(int kx, int ky, glm::vec2 from, glm::vec2 step, int n) const {
    const glm::vec2 to = from + float(n - 1) * step;
    return inside(a_, kx, ky, from, to, n) && (!two_ || inside(b_, kx, ky, from, to, n));
  }
  // The longest run from `from` inside the copy (kx, ky), when the whole count
  // is not: worked out along each axis of each level, then checked (texture.cpp).
  int shorter_run(int kx, int ky, glm::vec2 from, glm::vec2 step, int count) const;
  // x = u w - 0.5 (the tap coordinate bilinear() works out) within
  // [kx w, kx w + w - 1), so that floor(x) and floor(x) + 1 are taps of the
  // copy, by a margin at both ends of the segment, and the same for v. The
  // steps are monotonic, so the uvs between stay between the ends but for the
  // rounding of the n additions and of `to`: each below u 2^-24 for u below
  // kx + 1, so below (n + 2) (kx + 1) w 2^-24 texels together, and x's own two
  // roundings, each below half an ulp of (kx + 1) w. The margin is twice that,
  // and the bounds are compared in doubles, exactly.
  static double margin(int n, int64_t far_end) { return double(n + 8) * double(far_end) * 0x1p-23; }
  // The tap coordinate of u along an axis of n texels (texel centres sit at
  // (i + 0.5) / n): one expression for the lookup and for every test of where
  // its taps fall, so the tests see the floats the lookup works with.
  // (Also on Lanes, four uvs at once: the same operations per lane.)
  template <class T>
  static T tap(T u, int n) { return u * float(n) - 0.5f; }
  // A necessary condition of inside(lv, kx, ky, from, from, 1): the tap
  // coordinate at `from` (tap(), as inside() has it) within [kx w, kx w + w - 1)
  // and the same for v. Up to kMaxCopyTexels, where inside() stops, those
  // bounds are whole numbers exact in floats; beyond it inside() says no anyway.
  static bool first_inside(const Level& lv, int kx, int ky, glm::vec2 from) {
    const float x0 = tap(from.x, lv.width), y0 = tap(from.y, lv.height);
    const float lo_x = float(int64_t(kx) * lv.width), lo_y = float(int64_t(ky) * lv.height);
    return x0 >= lo_x && x0 < lo_x + float(lv.width - 1) && y0 >= lo_y && y0 < lo_y + float(lv.height - 1);
  }
  static bool inside(const Level& lv, int kx, int ky, glm::vec2 from, glm::vec2 to, int n) {
    const int64_t ex = int64_t(kx + 1) * lv.width, ey = int64_t(ky + 1) * lv.height;  // the copy's far ends, in texels
    if (ex > kMaxCopyTexels || ey > kMaxCopyTexels) return false;
    const double mx = margin(n, ex), my = margin(n, ey);
    const float x0 = tap(from.x, lv.width), x1 = tap(to.x, lv.width);
    const float y0 = tap(from.y, lv.height), y1 = tap(to.y, lv.height);
    return double(std::min(x0, x1)) >= double(ex - lv.width) + mx && double(std::max(x0, x1)) < double(ex - 1) - mx &&
           double(std::min(y0, y1)) >= double(ey - lv.height) + my && double(std::max(y0, y1)) < double(ey - 1) - my;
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
[[gnu::always_inline]] inline TextureSampler::Lanes TextureSampler::bilinear(const Level& lv, glm::vec2 uv,
                                                                            ptrdiff_t shift) {
  using namespace texture_detail;
  // Texel centres sit at (i + 0.5) / n. Repeat modes are periodic, so far-away
  // coordinates are brought near the texture first (keeps float precision and
  // the int conversion in range); clamping needs no such care.
  float u = uv.x, v = uv.y;
  if (!kInside && !(std::fabs(u) < 1e4f))
    u = lv.wrap_s == Wrap::ClampToEdge ? std::clamp(u, -1.0f, 2.0f) : u - 2.0f * std::floor(0.5f * u);
  if (!kInside && !(std::fabs(v) < 1e4f))
    v = lv.wrap_t == Wrap::ClampToEdge ? std::clamp(v, -1.0f, 2.0f) : v - 2.0f * std::floor(0.5f * v);
  float x = tap(u, lv.width), y = tap(v, lv.height);
  int x0 = kInside ? int(x) : ifloor(x), y0 = kInside ? int(y) : ifloor(y);  // inside: x, y >= 0
  float tx = x - float(x0), ty = y - float(y0);
  static_assert(sizeof(glm::vec4) == sizeof(Lanes));
  if (kInside) {  // the copy's taps (x0, y0) to (x0 + 1, y0 + 1), less its offset
    const glm::vec4* p = lv.texels + (ptrdiff_t(y0) * lv.width + x0 - shift);
    return blend(p, p + 1, p + lv.width, p + lv.width + 1, tx, ty);
  }
  int xa, xb, ya, yb;
  wrap_pair(x0, lv.width, lv.wrap_s, &xa, &xb);
  wrap_pair(y0, lv.height, lv.wrap_t, &ya, &yb);
  const glm::vec4* row_a = lv.texels + size_t(ya) * lv.width;
  const glm::vec4* row_b = lv.texels + size_t(yb) * lv.width;
  return blend(row_a + xa, row_a + xb, row_b + xa, row_b + xb, tx, ty);
}

// bilinear<true>'s arithmetic lane by lane: tap(), the truncation (the taps
// of a copy are at x, y >= 0), the fractions, then each texel's address and
// blend as there.
[[gnu::always_inline]] inline void TextureSampler::bilinear4(const Level& lv, const float* u, const float* v, ptrdiff_t shift,
                                                             Lanes* out) {
  Lanes us, vs;
  std::memcpy(&us, u, sizeof us);
  std::memcpy(&vs, v, sizeof vs);
  const Lanes x = tap(us, lv.width), y = tap(vs, lv.height);
  typedef int Ints __attribute__((vector_size(16)));
  const Ints x0 = __builtin_convertvector(x, Ints), y0 = __builtin_convertvector(y, Ints);  // truncation
  const Lanes tx = x - __builtin_convertvector(x0, Lanes), ty = y - __builtin_convertvector(y0, Lanes);
  for (int k = 0; k < 4; ++k) {
    const glm::vec4* p = lv.texels + (ptrdiff_t(y0[k]) * lv.width + x0[k] - shift);
    out[k] = blend(p, p + 1, p + lv.width, p + lv.width + 1, tx[k], ty[k]);
  }
}

}  // namespace lumitex
