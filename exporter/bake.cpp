#include "exporter/bake.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "exporter/gutter.h"
#include "exporter/pack.h"

namespace lumitex {

std::vector<FixedTriangle> chart_triangles_fixed(const Chart& c) {
  const int gutter = c.gutter;
  std::vector<FixedTriangle> out(c.triangles.size());
  const double d = c.texels_per_metre;
  for (size_t t = 0; t < c.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      glm::dvec2 q = c.corners_m[3 * t + k] * d;
      // Never past the chart's texel extent (the size was rounded up from it).
      q = glm::clamp(q, glm::dvec2(0.0), glm::dvec2(c.width_px, c.height_px));
      glm::dvec2 r = c.rotated ? glm::dvec2(q.y, c.width_px - q.x) : q;
      out[t].x[k] = snap_to_subpixel(r.x + gutter);
      out[t].y[k] = snap_to_subpixel(r.y + gutter);
    }
  return out;
}

namespace {

// Barycentric coordinates (of corners 1 and 2) as affine functions of the texel
// position, from the snapped corners.
struct BaryPlane {
  double x0, y0, b1x, b1y, b2x, b2y;
  double b1(double x, double y) const { return b1x * (x - x0) + b1y * (y - y0); }
  double b2(double x, double y) const { return b2x * (x - x0) + b2y * (y - y0); }
};

BaryPlane make_plane(const FixedTriangle& f) {
  const double s = 1.0 / double(kSubpixel);
  double x0 = f.x[0] * s, y0 = f.y[0] * s, x1 = f.x[1] * s, y1 = f.y[1] * s, x2 = f.x[2] * s, y2 = f.y[2] * s;
  double D = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
  return {x0, y0, (y2 - y0) / D, -(x2 - x0) / D, -(y1 - y0) / D, (x1 - x0) / D};
}

// Nearest point of the triangle to p, as barycentrics (b1, b2), and its squared distance.
double nearest_on_triangle(const FixedTriangle& f, const BaryPlane& pl, double px, double py, double* b1,
                           double* b2) {
  double u = pl.b1(px, py), v = pl.b2(px, py);
  if (u >= 0 && v >= 0 && u + v <= 1) { *b1 = u; *b2 = v; return 0.0; }
  const double s = 1.0 / double(kSubpixel);
  glm::dvec2 P[3] = {{f.x[0] * s, f.y[0] * s}, {f.x[1] * s, f.y[1] * s}, {f.x[2] * s, f.y[2] * s}};
  glm::dvec2 p(px, py);
  double best = std::numeric_limits<double>::max();
  for (int k = 0; k < 3; ++k) {
    glm::dvec2 a = P[k], e = P[(k + 1) % 3] - a;
    double len2 = glm::dot(e, e);
    double t = len2 > 0 ? std::clamp(glm::dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
    glm::dvec2 q = a + t * e;
    double d2 = glm::dot(p - q, p - q);
    if (d2 < best) {
      best = d2;
      // Barycentrics of a point on edge k: corner k weight 1-t, corner k+1 weight t.
      double w[3] = {0, 0, 0};
      w[k] = 1 - t;
      w[(k + 1) % 3] = t;
      *b1 = w[1];
      *b2 = w[2];
    }
  }
  return best;
}

// The textures' mip level from how many output texels cover one unit of uv0 area.
void set_texture_footprint(const Scene& scene, const SurfaceTriangle& st, const FixedTriangle& f,
                           TriangleShader& shader) {
  if (shader.linear()) return;
  const Primitive& pr = scene.primitives[st.prim];
  glm::dvec2 a(pr.uv0[pr.indices[3 * st.index + 1]] - pr.uv0[pr.indices[3 * st.index]]);
  glm::dvec2 b(pr.uv0[pr.indices[3 * st.index + 2]] - pr.uv0[pr.indices[3 * st.index]]);
  double uv_area2 = std::fabs(a.x * b.y - a.y * b.x);
  double px_area2 = std::fabs(double(doubled_area(f))) / double(kSubpixel * kSubpixel);
  shader.set_footprint(uv_area2 > 0 ? px_area2 / uv_area2 : 0.0);
}

// Four floats in one vector register (GCC's vector extension: SSE on x86-64,
// NEON on ARM); each lane's arithmetic is a float's.
using Lanes = TextureSampler::Lanes;

// non_negative() of the lanes' first three floats, stored at `to`.
inline void store_non_negative(Lanes v, glm::vec3* to) {
  typedef float Pair __attribute__((vector_size(8)));
  const Lanes zero = {0.0f, 0.0f, 0.0f, 0.0f};
  const Lanes kept = v < zero ? zero : v;
  // Lanes 0-1 and lane 2 stored from the register: a copy of 12 bytes of it
  // went by the stack, and the load of its last 4 waited for the store.
  const Pair xy = __builtin_shufflevector(kept, kept, 0, 1);
  const float z = kept[2];
  std::memcpy(to, &xy, sizeof xy);
  std::memcpy(reinterpret_cast<float*>(to) + 2, &z, sizeof z);
}

// glm::max(v, vec3(0)) component by component, the same floats (a NaN stays),
// without glm's call through a function pointer per component.
inline glm::vec3 non_negative(const glm::vec3& v) {
  return {v.x < 0.0f ? 0.0f : v.x, v.y < 0.0f ? 0.0f : v.y, v.z < 0.0f ? 0.0f : v.z};
}

// One row of the ring's dilation: col = the OR of a row with the rows above and
// below (either may be absent at the rectangle's border).
void dilate_columns(const uint8_t* __restrict mid, const uint8_t* __restrict above, const uint8_t* __restrict below,
                    uint8_t* __restrict col, int w) {
  if (below)
    for (int x = 0; x < w; ++x) col[x] = uint8_t(mid[x] | above[x] | below[x]);
  else
    for (int x = 0; x < w; ++x) col[x] = uint8_t(mid[x] | above[x]);
}

// The empty texels of a row (as it was, `row`) with a non-empty texel among
// their 3x3 neighbours (col[-1..w] holds the column ORs) become kEdge in `out`;
// adds the row's owned and edge texels to the counts.
void mark_ring(const uint8_t* __restrict row, const uint8_t* __restrict col, uint8_t* __restrict out, int w,
               uint64_t* owned, uint64_t* edge) {
  // Branch-free, so GCC vectorises it: kEmpty is 0, so a texel that is not
  // empty keeps its state, and an empty one becomes kEdge where a neighbour is set.
  static_assert(kEmpty == 0);
  uint32_t o = 0, e = 0;  // w < 2^31
  for (int x = 0; x < w; ++x) {
    const uint8_t r = row[x], near = uint8_t(col[x - 1] | col[x] | col[x + 1]);
    const uint8_t v = uint8_t(r | ((r == 0) & (near != 0)) * uint8_t(kEdge));
    out[x] = v;
    o += v == kOwned;
    e += v == kEdge;
  }
  *owned += o;
  *edge += e;
}

// The values of a chart's edge texels, after every triangle is rasterized:
// those touched but owned by none (state kEdge), and the ring of empty texels
// within one texel of a touched or owned one (a viewer's bilinear footprint of
// a point on the chart reaches that far). Each takes the value at the nearest
// point of the nearest triangle (ties to the lowest triangle index, so the
// bytes do not depend on anything but the chart).
void set_edge_values(const Scene& scene, const Surface& surface, const Chart& c, BakeQuantity quantity,
                     const std::vector<FixedTriangle>& fixed, ChartTexels* out) {
  const int W = out->width, H = out->height;
  std::vector<uint8_t>& state = out->state;
  // The ring: a 3x3 dilation of the non-empty texels, one row at a time (the
  // column OR of three rows, then three neighbours along the row), written in
  // place: the row above is read from a copy of it as it was.
  std::vector<uint8_t> column(size_t(W) + 2, 0), above(size_t(W), 0), original(size_t(W), 0);
  for (int y = 0; y < H; ++y) {
    uint8_t* mid = &state[size_t(y) * W];
    const uint8_t* down = y + 1 < H ? &state[size_t(y + 1) * W] : nullptr;
    uint8_t* col = column.data() + 1;  // col[-1] and col[W] stay 0
    dilate_columns(mid, above.data(), down, col, W);
    std::copy(mid, mid + W, original.data());
    mark_ring(original.data(), col, mid, W, &out->owned, &out->edge);
    above.swap(original);
  }

  // Triangles by 8x8-texel cell, each under its box widened by 3 texels: an
  // edge texel is at most 2.2 texels from its nearest triangle (within one texel
  // of a texel whose square meets it).
  constexpr int kCell = 8;
  constexpr double kReach = 3.0;
  const int gw = (W + kCell - 1) / kCell, gh = (H + kCell - 1) / kCell;
  const double s = 1.0 / double(kSubpixel);
  struct Box { double x0, y0, x1, y1; };
  std::vector<Box> box(fixed.size());
  std::vector<BaryPlane> plane(fixed.size());
  std::vector<uint32_t> cell_start(size_t(gw) * gh + 1, 0), cell_tri;
  auto cells_of = [&](const Box& b, int* cx0, int* cy0, int* cx1, int* cy1) {
    *cx0 = std::clamp(int(std::floor(b.x0 / kCell)), 0, gw - 1);
    *cx1 = std::clamp(int(std::floor(b.x1 / kCell)), 0, gw - 1);
    *cy0 = std::clamp(int(std::floor(b.y0 / kCell)), 0, gh - 1);
    *cy1 = std::clamp(int(std::floor(b.y1 / kCell)), 0, gh - 1);
  };
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (size_t k = 1; k < cell_start.size(); ++k) cell_start[k] += cell_start[k - 1];
      cell_tri.resize(cell_start.back());
      fill.assign(cell_start.begin(), cell_start.end() - 1);
    }
    for (size_t t = 0; t < fixed.size(); ++t) {
      const FixedTriangle& f = fixed[t];
      if (doubled_area(f) == 0) continue;  // sampled directly (degenerate in uv)
      if (pass == 0) {
        plane[t] = make_plane(f);
        box[t] = {std::min({f.x[0], f.x[1], f.x[2]}) * s - kReach, std::min({f.y[0], f.y[1], f.y[2]}) * s - kReach,
                  std::max({f.x[0], f.x[1], f.x[2]}) * s + kReach, std::max({f.y[0], f.y[1], f.y[2]}) * s + kReach};
      }
      int cx0, cy0, cx1, cy1;
      cells_of(box[t], &cx0, &cy0, &cx1, &cy1);
      for (int cy = cy0; cy <= cy1; ++cy)
        for (int cx = cx0; cx <= cx1; ++cx) {
          const size_t cell = size_t(cy) * gw + cx;
          if (pass == 0) ++cell_start[cell + 1];
          else cell_tri[fill[cell]++] = uint32_t(t);
        }
    }
  }

  // Neighbouring edge texels mostly share their nearest triangle, or take
  // turns between a few along the chart's rim: the last kShaders shaders are
  // kept (with one, 54 % of the paper scene's edge texels made a new one).
  constexpr int kShaders = 4;
  std::optional<TriangleShader> shaders[kShaders];
  uint32_t shader_t[kShaders];
  std::fill_n(shader_t, kShaders, UINT32_MAX);
  int next_shader = 0;  // the slot a new shader replaces, round robin
  const uint8_t* const first = state.data();
  const size_t n = state.size();
  uint32_t last_t = UINT32_MAX;  // the last edge texel's nearest triangle
  for (const uint8_t* p = first; (p = static_cast<const uint8_t*>(std::memchr(p, kEdge, n - size_t(p - first)))); ++p) {
    const size_t i = size_t(p - first);
    const double px = double(i % W) + 0.5, py = double(i / W) + 0.5;
    const size_t cell = size_t(int(py) / kCell) * gw + size_t(int(px) / kCell);
    // The nearest triangle, ties to the smaller index (the cell lists are in
    // index order). The last texel's is tried first: it is mostly this one's
    // too, and its distance lets the rest be passed over by their boxes.
    double best = std::numeric_limits<double>::max(), b1 = 0, b2 = 0;
    uint32_t best_t = UINT32_MAX;
    auto in_box = [&](const Box& b) { return !(px < b.x0 || px > b.x1 || py < b.y0 || py > b.y1); };
    if (last_t != UINT32_MAX && in_box(box[last_t])) {  // then it is in this cell's list
      best = nearest_on_triangle(fixed[last_t], plane[last_t], px, py, &b1, &b2);
      best_t = last_t;
    }
    for (uint32_t k = cell_start[cell]; k < cell_start[cell + 1]; ++k) {
      const uint32_t t = cell_tri[k];
      if (best == 0.0 && t > best_t) break;  // a later one at distance 0 loses the tie
      if (t == best_t) continue;
      const Box& b = box[t];
      if (!in_box(b)) continue;
      // The squared distance to the triangle's own box (the stored one less
      // the reach) is at most the triangle's: one beyond the best cannot win
      // (a margin far above the roundings of either).
      const double dx = std::max({0.0, b.x0 + kReach - px, px - (b.x1 - kReach)});
      const double dy = std::max({0.0, b.y0 + kReach - py, py - (b.y1 - kReach)});
      if (dx * dx + dy * dy > best + 1e-9) continue;
      double c1, c2;
      const double d2 = nearest_on_triangle(fixed[t], plane[t], px, py, &c1, &c2);
      if (d2 < best || (d2 == best && t < best_t)) {
        best = d2; best_t = t; b1 = c1; b2 = c2;
        if (d2 == 0.0) break;  // ties go to the smaller index, and the list goes up
      }
    }
    last_t = best_t;
    if (best_t == UINT32_MAX) { state[i] = kEmpty; --out->edge; continue; }  // no triangle within reach
    int slot = 0;
    while (slot < kShaders && shader_t[slot] != best_t) ++slot;
    if (slot == kShaders) {
      slot = next_shader;
      next_shader = (next_shader + 1) % kShaders;
      const SurfaceTriangle& st = surface.triangles[c.triangles[best_t]];
      shaders[slot].emplace(scene, st, c.side, quantity);
      set_texture_footprint(scene, st, fixed[best_t], *shaders[slot]);
      shader_t[slot] = best_t;
    }
    out->value[i] = non_negative(shaders[slot]->eval(b1, b2));
  }
}

}  // namespace

void bake_chart_values(const Scene& scene, const Surface& surface, const Chart& c, BakeQuantity quantity,
                       ChartTexels* out) {
  const int gutter = c.gutter;
  const int W = chart_rect_width(c);
  const int H = chart_rect_height(c);
  out->width = W;
  out->height = H;
  // Every texel is written before it leaves kEmpty, so the values need no
  // clearing (whole 2 M exports 1-8 % faster, docs/BENCHMARKS.md), and growing
  // them writes nothing (UninitializedAllocator).
  out->value.resize(size_t(W) * H);
  out->state.assign(size_t(W) * H, kEmpty);
  out->owned = out->edge = out->degenerate_uv = out->overlapping = 0;
  // A chart collapsed to one texel (its value is constant): every triangle maps
  // onto that texel's corner, too small to rasterize, so the texel is set
  // directly from the first triangle's centroid (the gutter fill copies it
  // around, so bilinear sampling at the corner reads it from all four taps).
  if (c.width_px == 1 && c.height_px == 1 && !c.triangles.empty()) {
    TriangleShader shader(scene, surface.triangles[c.triangles[0]], c.side, quantity);
    const size_t i = size_t(gutter) * W + size_t(gutter);
    out->value[i] = non_negative(shader.eval(1.0 / 3.0, 1.0 / 3.0));
    out->state[i] = kOwned;
    out->owned = 1;
    return;
  }
  std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
  std::vector<size_t> degenerate;  // triangles with area in space but none at 1/256 texel

  for (size_t t = 0; t < c.triangles.size(); ++t) {
    const FixedTriangle& f = fixed[t];
    int64_t area2 = doubled_area(f);
    if (area2 == 0) { ++out->degenerate_uv; degenerate.push_back(t); continue; }
    const SurfaceTriangle& st = surface.triangles[c.triangles[t]];
    TriangleShader shader(scene, st, c.side, quantity);
    BaryPlane pl = make_plane(f);
    set_texture_footprint(scene, st, f, shader);
    // The value is linear in the texel position when no texture is involved:
    // v(x, y) = v0 + dx * (x - x0) + dy * (y - y0).
    const glm::vec3 v0 = shader.vertex_value(0), d1 = shader.vertex_value(1) - v0, d2 = shader.vertex_value(2) - v0;
    const glm::vec3 vdx = float(pl.b1x) * d1 + float(pl.b2x) * d2, vdy = float(pl.b1y) * d1 + float(pl.b2y) * d2;
    // The same planes for the colour-texture fast path: uv0 and the factor A.
    const glm::vec2 uv_0 = shader.uv0(0), uv_1 = shader.uv0(1) - uv_0, uv_2 = shader.uv0(2) - uv_0;
    const glm::vec2 uv_dx = float(pl.b1x) * uv_1 + float(pl.b2x) * uv_2, uv_dy = float(pl.b1y) * uv_1 + float(pl.b2y) * uv_2;
    const glm::vec3 a_0 = shader.color_factor(0), a_1 = shader.color_factor(1) - a_0, a_2 = shader.color_factor(2) - a_0;
    const glm::vec3 a_dx = float(pl.b1x) * a_1 + float(pl.b2x) * a_2, a_dy = float(pl.b1y) * a_1 + float(pl.b2y) * a_2;

    rasterize(f, W, H, [&](const RowSpans& r) __attribute__((always_inline)) {
      const double cy = r.y + 0.5;
      glm::vec3* row = &out->value[size_t(r.y) * W];
      uint8_t* state = &out->state[size_t(r.y) * W];
      if (r.own_begin < r.own_end) {
        if (shader.linear()) {
          // glm's float per component, in four lanes of one vector register
          // (the fourth unused), and the span's end in a local: a byte store
          // may alias anything, so a value read through a reference would be
          // loaded again at every texel.
          const glm::vec3 start = v0 + float((r.own_begin + 0.5) - pl.x0) * vdx + float(cy - pl.y0) * vdy;
          Lanes v = {start.x, start.y, start.z, 0.0f};
          const Lanes step = {vdx.x, vdx.y, vdx.z, 0.0f};
          const int end = r.own_end;
          uint64_t overlapping = 0;
          for (int i = r.own_begin; i < end; ++i, v += step) {
            if (state[i] == kOwned) { ++overlapping; continue; }
            state[i] = kOwned;
            store_non_negative(v, &row[i]);  // rounding must not make light negative
          }
          out->overlapping += overlapping;
        } else if (shader.color_texture_only()) {
          // L = tex(uv) * A + SelfLum, with uv and A stepped linearly along the row.
          // In lanes and locals, as the untextured loop above.
          glm::vec2 uv = uv_0 + float((r.own_begin + 0.5) - pl.x0) * uv_dx + float(cy - pl.y0) * uv_dy;
          const glm::vec3 a_start = a_0 + float((r.own_begin + 0.5) - pl.x0) * a_dx + float(cy - pl.y0) * a_dy;
          const glm::vec3 self_v = shader.self_luminance();
          Lanes a = {a_start.x, a_start.y, a_start.z, 0.0f};
          const Lanes a_step = {a_dx.x, a_dx.y, a_dx.z, 0.0f}, self = {self_v.x, self_v.y, self_v.z, 0.0f};
          const glm::vec2 uv_step = uv_dx;
          const int end = r.own_end;
          uint64_t overlapping = 0;
          const TextureSampler& tex = shader.color_sampler();
          // Runs of texels whose taps lie in one copy of the texture (the
          // texture itself, or one tile of a repeated one) step without a wrap;
          // a texel near a copy's edge takes the wrap on its own. The loop is
          // written out twice: one generic lambda for both took the textured
          // kernel from 149-151 to 138-140 Mtexels/s.
          for (int i = r.own_begin; i < end;) {
            TextureSampler::Tile tile;
            const int n = tex.inside_run(uv, uv_step, end - i, &tile);
            if (n) {
              const int stop = i + n;
              // Four texels at a time, their taps found in vectors (lanes_in4);
              // uv and A still stepped texel by texel, as below.
              for (; stop - i >= 4; i += 4) {
                float us[4], vs[4];
                for (int k = 0; k < 4; ++k, uv += uv_step) us[k] = uv.x, vs[k] = uv.y;
                Lanes t[4];
                tex.lanes_in4(us, vs, tile, t);
                for (int k = 0; k < 4; ++k, a += a_step) {
                  if (state[i + k] == kOwned) { ++overlapping; continue; }
                  state[i + k] = kOwned;
                  store_non_negative(t[k] * a + self, &row[i + k]);
                }
              }
              for (; i < stop; ++i, uv += uv_step, a += a_step) {
                if (state[i] == kOwned) { ++overlapping; continue; }
                state[i] = kOwned;
                store_non_negative(tex.lanes_in(uv, tile) * a + self, &row[i]);
              }
            } else {
              if (state[i] == kOwned) ++overlapping;
              else {
                state[i] = kOwned;
                store_non_negative(tex.lanes(uv) * a + self, &row[i]);
              }
              ++i, uv += uv_step, a += a_step;
            }
          }
          out->overlapping += overlapping;
        } else {
          double b1 = pl.b1(r.own_begin + 0.5, cy), b2 = pl.b2(r.own_begin + 0.5, cy);
          for (int i = r.own_begin; i < r.own_end; ++i, b1 += pl.b1x, b2 += pl.b2x) {
            if (state[i] == kOwned) { ++out->overlapping; continue; }
            state[i] = kOwned;
            row[i] = non_negative(shader.eval(b1, b2));
          }
        }
      }
      // Touched but not (yet) owned: an edge texel unless a later triangle owns it.
      for (int i = r.touch_begin; i < r.own_begin; ++i)
        if (state[i] == kEmpty) state[i] = kEdge;
      for (int i = std::max(r.own_end, r.touch_begin); i < r.touch_end; ++i)
        if (state[i] == kEmpty) state[i] = kEdge;
    });
  }
  set_edge_values(scene, surface, c, quantity, fixed, out);
  // A triangle thinner than the fixed-point grid (a sliver 1 mm wide at a
  // density of texels per kilometre) has no area to rasterize, but a viewer
  // still samples the texels along it: those still empty take its value at
  // points spread over it, half a texel apart along its longest side.
  for (size_t t : degenerate) {
    const FixedTriangle& f = fixed[t];
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      longest = std::max(longest, std::hypot(double(f.x[j] - f.x[k]), double(f.y[j] - f.y[k])) / double(kSubpixel));
    }
    const int n = std::clamp(int(std::ceil(2.0 * longest)) + 1, 2, 512);
    const SurfaceTriangle& st = surface.triangles[c.triangles[t]];
    TriangleShader shader(scene, st, c.side, quantity);
    for (int a = 0; a < n; ++a)
      for (int b = 0; a + b < n; ++b) {
        const double b1 = double(a) / double(n - 1), b2 = double(b) / double(n - 1), b0 = 1.0 - b1 - b2;
        const double x = (b0 * double(f.x[0]) + b1 * double(f.x[1]) + b2 * double(f.x[2])) / double(kSubpixel);
        const double y = (b0 * double(f.y[0]) + b1 * double(f.y[1]) + b2 * double(f.y[2])) / double(kSubpixel);
        const int tx = std::clamp(int(std::floor(x)), 0, W - 1), ty = std::clamp(int(std::floor(y)), 0, H - 1);
        const size_t i = size_t(ty) * W + size_t(tx);
        if (out->state[i] != kEmpty) continue;
        out->state[i] = kEdge;
        ++out->edge;
        out->value[i] = non_negative(shader.eval(b1, b2));
      }
  }
}

glm::u8vec3 chart_color(const Chart& c) {
  // splitmix64 of the rectangle's corner, which no other chart shares.
  uint64_t h = (uint64_t(uint32_t(c.atlas)) << 42) ^ (uint64_t(uint32_t(c.x)) << 21) ^ uint64_t(uint32_t(c.y));
  h += 0x9e3779b97f4a7c15ull;
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  h ^= h >> 31;
  // Each channel in 40..250 in steps of 30 (8 values, 512 colours), so a
  // mix of two differs from either by at least 15 levels in some channel.
  return glm::u8vec3(uint8_t(40 + 30 * (h & 7)), uint8_t(40 + 30 * ((h >> 3) & 7)), uint8_t(40 + 30 * ((h >> 6) & 7)));
}

namespace {

// Eight texels a step over the whole eights of n, for CPUs with AVX2 (chosen
// at run time; the build targets plain x86-64): map_reinhard_run's operations
// lane for lane, in its order, so the bytes are the same. No FMA: "avx2" alone does not enable it,
// so GCC cannot fuse a multiply and an add into one rounding.
__attribute__((target("avx2"))) uint64_t map_reinhard_run8(const ToneMapper& tone, const float* table,
                                                            const glm::vec3* value, int n, int px, int py,
                                                            uint8_t* rgb) {
  const double scale = tone.scale, lw = scale * tone.white_nits, inv_lw2 = 1.0 / (lw * lw);
  const __m256d vscale = _mm256_set1_pd(scale), vinv = _mm256_set1_pd(inv_lw2), one = _mm256_set1_pd(1.0);
  const __m256 zero = _mm256_setzero_ps(), onef = _mm256_set1_ps(1.0f),
               lut_size = _mm256_set1_ps(float(SrgbEncoder::kLutSize));
  const __m256 toe_end = _mm256_set1_ps(SrgbEncoder::kToeEnd), toe_slope = _mm256_set1_ps(SrgbEncoder::kToeScale);
  const float d0 = SrgbEncoder::threshold(px, py), d1 = SrgbEncoder::threshold(px + 1, py),
              d2 = SrgbEncoder::threshold(px + 2, py), d3 = SrgbEncoder::threshold(px + 3, py);
  const __m256 dither = _mm256_setr_ps(d0, d1, d2, d3, d0, d1, d2, d3);  // the period of 4, twice
  const __m256i q255 = _mm256_set1_epi32(255);
  // Eight texels' 24 floats in three loads, regrouped by channel: a blend puts
  // each channel's eight values in distinct lanes, a permutation in order.
  const __m256i r_order = _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5), g_order = _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6),
                b_order = _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7);
  // Each 128-bit half's four texels (one 32-bit lane each, r g b from the
  // lowest byte) packed into its lowest 12 bytes.
  const __m256i pack3 = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
                                         0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  __m256i clipped8 = _mm256_setzero_si256();
  int k = 0;
  for (; k + 8 <= n; k += 8, rgb += 24) {
    const float* v = &value[k].r;
    const __m256 a = _mm256_loadu_ps(v), b8 = _mm256_loadu_ps(v + 8), c8 = _mm256_loadu_ps(v + 16);
    const __m256 r = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(a, b8, 0x92), c8, 0x24), r_order);
    const __m256 g = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(a, b8, 0x24), c8, 0x49), g_order);
    const __m256 b = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(a, b8, 0x49), c8, 0x92), b_order);
    const __m256 y = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(kLumaR), r), _mm256_mul_ps(_mm256_set1_ps(kLumaG), g)),
                                   _mm256_mul_ps(_mm256_set1_ps(kLumaB), b));  // luminance_y
    // (A lambda would not take the function's target, so written out twice.)
    const __m256d ls_lo = _mm256_mul_pd(vscale, _mm256_cvtps_pd(_mm256_castps256_ps128(y)));
    const __m256d ls_hi = _mm256_mul_pd(vscale, _mm256_cvtps_pd(_mm256_extractf128_ps(y, 1)));
    const __m128 f_lo = _mm256_cvtpd_ps(
        _mm256_div_pd(_mm256_mul_pd(vscale, _mm256_add_pd(one, _mm256_mul_pd(ls_lo, vinv))), _mm256_add_pd(one, ls_lo)));
    const __m128 f_hi = _mm256_cvtpd_ps(
        _mm256_div_pd(_mm256_mul_pd(vscale, _mm256_add_pd(one, _mm256_mul_pd(ls_hi, vinv))), _mm256_add_pd(one, ls_hi)));
    const __m256 f = _mm256_and_ps(_mm256_set_m128(f_hi, f_lo), _mm256_cmp_ps(y, zero, _CMP_GT_OQ));  // 0 where !(y > 0)
    const __m256 c[3] = {_mm256_mul_ps(r, f), _mm256_mul_ps(g, f), _mm256_mul_ps(b, f)};
    clipped8 = _mm256_sub_epi32(clipped8, _mm256_castps_si256(_mm256_or_ps(
        _mm256_or_ps(_mm256_cmp_ps(c[0], onef, _CMP_GT_OQ), _mm256_cmp_ps(c[1], onef, _CMP_GT_OQ)), _mm256_cmp_ps(c[2], onef, _CMP_GT_OQ))));
    __m256i q[3];
    for (int ch = 0; ch < 3; ++ch) {
      const __m256 inside = _mm256_and_ps(_mm256_cmp_ps(c[ch], zero, _CMP_GT_OQ), _mm256_cmp_ps(c[ch], onef, _CMP_LT_OQ));
      const __m256 x = _mm256_and_ps(c[ch], inside);  // 0 outside (0, 1): a safe index
      const __m256 fi = _mm256_mul_ps(x, lut_size);
      const __m256i i = _mm256_cvttps_epi32(fi);
      const __m256 t = _mm256_sub_ps(fi, _mm256_cvtepi32_ps(i));
      // Each lane's two entries, table[i] and table[i + 1], in one 8-byte
      // load, then split into the lower and the upper entries. AVX2's gathers
      // were slower: the display mapping and gutters of `lumitex_bench kernel`
      // on the 2 M scene took 0.61-0.65 s with these loads, 0.63 with one
      // 8-byte gather per four lanes and 0.66 with two 4-byte gathers per eight.
      alignas(32) int32_t idx[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(idx), i);
      auto pair = [table](int at) {  // movq: _mm_loadl_epi64 reads 8 bytes at any alignment
        return _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(table + at)));
      };
      auto pairs2 = [&](int a, int b) { return _mm_movelh_ps(pair(a), pair(b)); };
      const __m256 p03 = _mm256_set_m128(pairs2(idx[2], idx[3]), pairs2(idx[0], idx[1]));
      const __m256 p47 = _mm256_set_m128(pairs2(idx[6], idx[7]), pairs2(idx[4], idx[5]));
      const __m256 lo = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(p03, p47, _MM_SHUFFLE(2, 0, 2, 0))), 0xD8));
      const __m256 hi = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(p03, p47, _MM_SHUFFLE(3, 1, 3, 1))), 0xD8));
      const __m256 lerp = _mm256_add_ps(lo, _mm256_mul_ps(t, _mm256_sub_ps(hi, lo)));
      const __m256 toe = _mm256_cmp_ps(x, toe_end, _CMP_LT_OQ);
      const __m256 e = _mm256_blendv_ps(lerp, _mm256_mul_ps(toe_slope, x), toe);
      __m256i qi = _mm256_cvttps_epi32(_mm256_add_ps(e, dither));
      const __m256i in = _mm256_castps_si256(inside);
      const __m256i above = _mm256_castps_si256(_mm256_cmp_ps(c[ch], onef, _CMP_GE_OQ));
      qi = _mm256_or_si256(_mm256_and_si256(in, qi), _mm256_and_si256(above, q255));
      q[ch] = _mm256_min_epi32(qi, q255);
    }
    const __m256i px8 = _mm256_shuffle_epi8(
        _mm256_or_si256(_mm256_or_si256(q[0], _mm256_slli_epi32(q[1], 8)), _mm256_slli_epi32(q[2], 16)), pack3);
    const __m128i lo4 = _mm256_castsi256_si128(px8), hi4 = _mm256_extracti128_si256(px8, 1);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(rgb), lo4);
    const uint32_t lo_tail = uint32_t(_mm_extract_epi32(lo4, 2));
    std::memcpy(rgb + 8, &lo_tail, 4);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(rgb + 12), hi4);
    const uint32_t hi_tail = uint32_t(_mm_extract_epi32(hi4, 2));
    std::memcpy(rgb + 20, &hi_tail, 4);
  }
  alignas(32) uint32_t lanes[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), clipped8);
  uint64_t clipped = 0;
  for (uint32_t l : lanes) clipped += l;
  return clipped;
}

}  // namespace

uint64_t map_reinhard_run(const ToneMapper& tone, const float* table, const glm::vec3* value, int n, int px, int py,
                          uint8_t* rgb, bool wide) {
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  uint64_t clipped_wide = 0;
  if (wide && has_avx2 && n >= 8) {
    clipped_wide = map_reinhard_run8(tone, table, value, n, px, py, rgb);
    const int done = n & ~7;  // the texels of its whole steps of eight
    value += done, n -= done, px += done, rgb += size_t(done) * 3;  // the rest four (then one) at a time
  }
  // Four texels a step, in SSE2: the luminance in floats, Reinhard's factor in
  // doubles, the three channels' table lerps and the dither in floats, each
  // the operations of map_tone_value in its order, so the bytes are its.
  const double scale = tone.scale, lw = scale * tone.white_nits, inv_lw2 = 1.0 / (lw * lw);
  const __m128d vscale = _mm_set1_pd(scale), vinv = _mm_set1_pd(inv_lw2), one = _mm_set1_pd(1.0);
  const __m128 zero = _mm_setzero_ps(), onef = _mm_set1_ps(1.0f), lut_size = _mm_set1_ps(float(SrgbEncoder::kLutSize));
  const __m128 toe_end = _mm_set1_ps(SrgbEncoder::kToeEnd), toe_slope = _mm_set1_ps(SrgbEncoder::kToeScale);
  // Along a row the dither repeats every 4 texels, the vectors' width: one
  // vector of thresholds for the whole run.
  static_assert(SrgbEncoder::kDitherPeriod == 4, "a step of four texels meets the dither in one phase");
  const __m128 dither = _mm_setr_ps(SrgbEncoder::threshold(px, py), SrgbEncoder::threshold(px + 1, py),
                                    SrgbEncoder::threshold(px + 2, py), SrgbEncoder::threshold(px + 3, py));
  const __m128i q255 = _mm_set1_epi32(255);
  // Each lane counts its clipped texels (a comparison's lane is -1 where true):
  // a popcount per step was a libgcc call (the build targets plain x86-64),
  // 1-2 % of a whole export.
  __m128i clipped4 = _mm_setzero_si128();
  int k = 0;
  for (; k + 4 <= n; k += 4, rgb += 12) {
    static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "texel values are read as floats");
    const float* v = &value[k].r;
    const __m128 r = _mm_setr_ps(v[0], v[3], v[6], v[9]), g = _mm_setr_ps(v[1], v[4], v[7], v[10]),
                 b = _mm_setr_ps(v[2], v[5], v[8], v[11]);
    const __m128 y = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(kLumaR), r), _mm_mul_ps(_mm_set1_ps(kLumaG), g)),
                                _mm_mul_ps(_mm_set1_ps(kLumaB), b));  // luminance_y
    auto factor = [&](__m128d yd) {
      const __m128d ls = _mm_mul_pd(vscale, yd);
      return _mm_cvtpd_ps(_mm_div_pd(_mm_mul_pd(vscale, _mm_add_pd(one, _mm_mul_pd(ls, vinv))), _mm_add_pd(one, ls)));
    };
    const __m128 f = _mm_and_ps(_mm_movelh_ps(factor(_mm_cvtps_pd(y)), factor(_mm_cvtps_pd(_mm_movehl_ps(y, y)))),
                                _mm_cmpgt_ps(y, zero));  // 0 where !(y > 0)
    const __m128 c[3] = {_mm_mul_ps(r, f), _mm_mul_ps(g, f), _mm_mul_ps(b, f)};
    clipped4 = _mm_sub_epi32(clipped4, _mm_castps_si128(_mm_or_ps(
                                           _mm_or_ps(_mm_cmpgt_ps(c[0], onef), _mm_cmpgt_ps(c[1], onef)), _mm_cmpgt_ps(c[2], onef))));
    __m128i q[3];  // each channel's bytes, one per 32-bit lane
    for (int ch = 0; ch < 3; ++ch) {
      const __m128 inside = _mm_and_ps(_mm_cmpgt_ps(c[ch], zero), _mm_cmplt_ps(c[ch], onef));
      const __m128 x = _mm_and_ps(c[ch], inside);  // 0 outside (0, 1): a safe index
      const __m128 fi = _mm_mul_ps(x, lut_size);
      const __m128i i = _mm_cvttps_epi32(fi);
      const __m128 t = _mm_sub_ps(fi, _mm_cvtepi32_ps(i));
      alignas(16) int32_t idx[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(idx), i);
      // Each lane's two entries, table[idx] and table[idx + 1], in one 8-byte
      // load, then the four pairs split into the lower and the upper entries.
      auto pair = [table](__m128 into, int at, bool high) {
        const __m64* p = reinterpret_cast<const __m64*>(table + at);
        return high ? _mm_loadh_pi(into, p) : _mm_loadl_pi(into, p);
      };
      const __m128 p01 = pair(pair(zero, idx[0], false), idx[1], true);  // lanes 0 and 1: lo, hi, lo, hi
      const __m128 p23 = pair(pair(zero, idx[2], false), idx[3], true);
      const __m128 lo = _mm_shuffle_ps(p01, p23, _MM_SHUFFLE(2, 0, 2, 0));
      const __m128 hi = _mm_shuffle_ps(p01, p23, _MM_SHUFFLE(3, 1, 3, 1));
      const __m128 lerp = _mm_add_ps(lo, _mm_mul_ps(t, _mm_sub_ps(hi, lo)));
      const __m128 toe = _mm_cmplt_ps(x, toe_end);
      const __m128 e = _mm_or_ps(_mm_and_ps(toe, _mm_mul_ps(toe_slope, x)), _mm_andnot_ps(toe, lerp));
      __m128i qi = _mm_cvttps_epi32(_mm_add_ps(e, dither));
      // Outside (0, 1): 255 at or above 1, else 0; inside at most 255.
      const __m128i in = _mm_castps_si128(inside);
      const __m128i above = _mm_castps_si128(_mm_cmpge_ps(c[ch], onef));
      qi = _mm_or_si128(_mm_and_si128(in, qi), _mm_and_si128(above, q255));
      const __m128i over = _mm_cmpgt_epi32(qi, q255);
      qi = _mm_or_si128(_mm_andnot_si128(over, qi), _mm_and_si128(over, q255));
      q[ch] = qi;
    }
    // Texel j's three bytes in lane j (r, g, b from the lowest), then four
    // 4-byte stores 3 bytes apart, each byte past a texel written again by the
    // next, and the last texel's 3 bytes alone (past them lies another chart).
    alignas(16) uint32_t px4[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(px4),
                    _mm_or_si128(_mm_or_si128(q[0], _mm_slli_epi32(q[1], 8)), _mm_slli_epi32(q[2], 16)));
    static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "a lane's lowest byte is stored first");
    for (int j = 0; j < 3; ++j) std::memcpy(rgb + 3 * j, &px4[j], 4);
    std::memcpy(rgb + 9, &px4[3], 3);
  }
  alignas(16) uint32_t lanes[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes), clipped4);
  uint64_t clipped = clipped_wide + lanes[0] + lanes[1] + lanes[2] + lanes[3];
  for (; k < n; ++k, rgb += 3) clipped += map_tone_value(tone, table, value[k], px + k, py, rgb);
  return clipped;
}

uint64_t map_chart_to_atlas(const ChartTexels& tx, const Chart& c, const DisplayMapping& m, uint8_t* atlas,
                            int atlas_size) {
  if (m.chart_colors) {  // the whole rectangle one colour: no gutter to fill
    const glm::u8vec3 flat = chart_color(c);
    for (int y = 0; y < tx.height; ++y)
      for (int x = 0; x < tx.width; ++x) {
        uint8_t* rgb = atlas + (size_t(c.y + y) * atlas_size + size_t(c.x + x)) * 3;
        rgb[0] = flat.r; rgb[1] = flat.g; rgb[2] = flat.b;
      }
    return 0;
  }
  // Everything the loop reads, in locals (map_tone_value says why).
  const ToneMapper tone = m.tone;
  const float* const srgb_table = m.encoder.table();
  const bool false_color = m.false_color;
  const glm::vec3* const value = tx.value.data();
  const uint8_t* const state = tx.state.data();
  const int w = tx.width, h = tx.height;
  uint64_t clipped = 0;
  const bool runs = !false_color && tone.op == ToneOperator::Reinhard;
  for (int y = 0; y < h; ++y) {
    const int ay = c.y + y;
    uint8_t* line = atlas + size_t(ay) * atlas_size * 3;
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (state[i] == kEmpty) continue;
      if (runs) {  // the run of baked texels from here, eight or four at a time
        static_assert(kEmpty == 0, "the run ends at the next zero byte");
        const void* stop = std::memchr(state + i + 1, 0, size_t(w - x - 1));
        const int end = stop ? int(static_cast<const uint8_t*>(stop) - (state + size_t(y) * w)) : w;
        clipped += map_reinhard_run(tone, srgb_table, value + i, end - x, c.x + x, ay, line + size_t(c.x + x) * 3);
        x = end - 1;
        continue;
      }
      const int ax = c.x + x;
      uint8_t* rgb = line + size_t(ax) * 3;
      const bool clip = false_color ? map_display_value(m, value[i], ax, ay, rgb)
                                    : map_tone_value(tone, srgb_table, value[i], ax, ay, rgb);
      clipped += clip;
    }
  }
  // kEmpty is 0, so the texel states are the gutter fill's "baked" mask as they are.
  fill_gutter(atlas, atlas_size, c.x, c.y, tx.width, tx.height, tx.state);
  return clipped;
}

RgbImage map_display_image(const std::vector<glm::vec3>& values, int width, int height, const DisplayMapping& m,
                           uint64_t* clipped) {
  RgbImage img;
  img.width = width;
  img.height = height;
  img.pixels.assign(size_t(width) * size_t(height) * 3, 0);
  uint64_t n = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = size_t(y) * size_t(width) + size_t(x);
      if (map_display_value(m, values[i], x, y, &img.pixels[i * 3])) ++n;
    }
  if (clipped) *clipped = n;
  return img;
}

}  // namespace lumitex
