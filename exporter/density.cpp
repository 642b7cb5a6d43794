#include "exporter/density.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "exporter/tonemap.h"

namespace lumitex {

void chart_size_px(const Chart& c, double d, int* w, int* h) {
  // A small relative slack keeps exact fits (extent * d integral) from rounding up.
  double fw = c.extent_m.x * d * (1.0 - 1e-12), fh = c.extent_m.y * d * (1.0 - 1e-12);
  *w = std::max(1, int(std::min(1e9, std::ceil(fw))));
  *h = std::max(1, int(std::min(1e9, std::ceil(fh))));
}

namespace {

// Luminance (or illuminance) Y at a vertex from the material's constant factors:
// the illumination's detail, textures aside (their rule is separate).
double vertex_y(const Scene& s, const Primitive& pr, const Material& m, uint32_t v, int side, bool illum) {
  glm::vec3 ef = pr.illuminance_front_lux[v], eb = pr.illuminance_back_lux[v];
  glm::vec3 seen = side ? eb : ef, through = side ? ef : eb;
  if (illum) return luminance_y(seen);
  float kd = m.kd_from_ktd ? 1.0f - m.ktd : m.kd;
  return luminance_y(m.color * (kd * seen + m.ktd * through) * float(1.0 / M_PI) + m.self_lum_nits);
}

// The noise of that value: the same formula with the illuminance's standard
// error in place of the illuminance (no self-luminance); 0 where unknown.
double vertex_y_sigma(const Primitive& pr, const Material& m, uint32_t v, int side, bool illum) {
  const bool has_f = !pr.illuminance_front_sigma_lux.empty(), has_b = !pr.illuminance_back_sigma_lux.empty();
  if (!has_f && !has_b) return 0.0;
  glm::vec3 sf = has_f ? pr.illuminance_front_sigma_lux[v] : glm::vec3(0.0f);
  glm::vec3 sb = has_b ? pr.illuminance_back_sigma_lux[v] : glm::vec3(0.0f);
  glm::vec3 seen = side ? sb : sf, through = side ? sf : sb;
  if (illum) return luminance_y(seen);
  float kd = m.kd_from_ktd ? 1.0f - m.ktd : m.kd;
  return luminance_y(m.color * (kd * seen + m.ktd * through) * float(1.0 / M_PI));
}


struct TriangleNeed {
  double texture = 0.0, detail = 0.0;
};

TriangleNeed triangle_need(const Scene& s, const SurfaceTriangle& t, int side, bool illum, const DisplayScalar& display,
                           double tol) {
  const Primitive& pr = s.primitives[t.prim];
  const Material& m = s.materials[pr.material];
  uint32_t v[3] = {pr.indices[3 * t.index], pr.indices[3 * t.index + 1], pr.indices[3 * t.index + 2]};
  glm::dvec3 p[3];
  triangle_positions(s, t, p);
  glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
  double area = 0.5 * glm::length(glm::cross(e1, e2));
  TriangleNeed need;
  if (!(area > 0)) return need;

  if (!illum && m.textured() && !pr.uv0.empty()) {
    glm::dvec2 a = glm::dvec2(pr.uv0[v[1]] - pr.uv0[v[0]]), b = glm::dvec2(pr.uv0[v[2]] - pr.uv0[v[0]]);
    double uv_area = 0.5 * std::fabs(a.x * b.y - a.y * b.x);
    for (int ti : {m.color_texture, m.ktd_texture, m.self_lum_texture}) {
      if (ti < 0) continue;
      const Texture& tx = s.textures[ti];
      double texels = uv_area * tx.width() * tx.height();
      need.texture = std::max(need.texture, std::sqrt(texels / area));
    }
  }

  double y[3], d[3], noise[3];
  for (int k = 0; k < 3; ++k) {
    y[k] = vertex_y(s, pr, m, v[k], side, illum);
    d[k] = display(y[k]);
    // The display value's standard error, through the display curve's slope there.
    const double sy = vertex_y_sigma(pr, m, v[k], side, illum);
    noise[k] = sy > 0 ? 0.5 * std::fabs(display(y[k] + sy) - display(std::max(0.0, y[k] - sy))) : 0.0;
  }
  // A step between two vertices counts only beyond the noise of their difference.
  auto beyond_noise = [&](int a, int b) {
    double step = d[b] - d[a], n = kNoiseSigmas * std::sqrt(noise[a] * noise[a] + noise[b] * noise[b]);
    return step > 0 ? std::max(0.0, step - n) : std::min(0.0, step + n);
  };
  // |grad d|^2 = D^T G^-1 D, with G the Gram matrix of the edges and D the value steps.
  double g11 = glm::dot(e1, e1), g12 = glm::dot(e1, e2), g22 = glm::dot(e2, e2);
  double det = g11 * g22 - g12 * g12;
  double d1 = beyond_noise(0, 1), d2 = beyond_noise(0, 2);
  if (det > 0) {
    double grad2 = (g22 * d1 * d1 - 2 * g12 * d1 * d2 + g11 * d2 * d2) / det;
    if (grad2 > 0) need.detail = std::sqrt(grad2) / (2.0 * tol);
  }
  for (int k = 0; k < 3; ++k) {
    int a = k, b = (k + 1) % 3;
    double len = glm::length(p[b] - p[a]);
    double bend = std::fabs(display(0.5 * (y[a] + y[b])) - 0.5 * (d[a] + d[b]));
    if (bend > tol && len > 0) need.detail = std::max(need.detail, std::sqrt(bend / tol) / len);
  }
  return need;
}

// What a chart's triangles need: the largest texture and detail densities,
// the texels each at its own density would cost, and the chart's area.
struct ChartNeed {
  double texture = 0.0, detail = 0.0, own_cost = 0.0, area = 0.0;
};

ChartNeed chart_need(const Scene& scene, const Surface& surface, const Chart& c, const DensitySettings& st, bool illum,
                     const DisplayScalar& display) {
  ChartNeed need;
  for (uint32_t t : c.triangles) {
    TriangleNeed n = triangle_need(scene, surface.triangles[t], c.side, illum, display, st.tolerance);
    need.texture = std::max(need.texture, n.texture);
    need.detail = std::max(need.detail, n.detail);
    glm::dvec3 p[3];
    triangle_positions(scene, surface.triangles[t], p);
    double a = 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    double d = std::min(std::max({st.texture_oversampling * n.texture, n.detail, st.min_texels_per_metre}),
                        st.max_texels_per_metre);
    need.own_cost += a * d * d;
    need.area += a;
  }
  return need;
}

}  // namespace

// Below this many texels a chart is not split for detail: the seam and its
// gutter would cost more than they save.
constexpr double kMinSplitTexels = 64.0 * 64.0;

void choose_densities(const Scene& scene, const Surface& surface, const DensitySettings& st, bool illum,
                      const DisplayScalar& display, std::vector<Chart>& charts, DensityStats* stats) {
  const int usable = st.atlas_size - st.rect_overhead;
  std::vector<Chart> pending;
  pending.swap(charts);
  // The given charts' needs, each chart's in its triangles' order, in parallel
  // (on one thread the stage took 0.23 s of the 2 M export, 0.27-0.28 s of the
  // paper scene's); a split chart's halves are measured as they come.
  std::vector<ChartNeed> given(pending.size());
  tbb::parallel_for(size_t(0), pending.size(), [&](size_t i) {
    if (pending[i].wanted_texels_per_metre <= 0.0) given[i] = chart_need(scene, surface, pending[i], st, illum, display);
  });
  // Charts are processed in order; a split chart's halves go to the back of the
  // queue and are handled the same way, so the result is deterministic.
  for (size_t i = 0; i < pending.size(); ++i) {
    Chart c = std::move(pending[i]);
    if (c.wanted_texels_per_metre <= 0.0) {
      // Texels the chart would need if each triangle had its own density
      // (own_cost), against what one density for the whole chart (the
      // maximum) costs.
      const ChartNeed n = i < given.size() ? given[i] : chart_need(scene, surface, c, st, illum, display);
      const double own_cost = n.own_cost, area = n.area;
      c.texture_texels_per_metre = n.texture;
      c.detail_texels_per_metre = n.detail;
      c.wanted_texels_per_metre =
          std::max({st.scale * std::max(st.texture_oversampling * n.texture, n.detail), st.min_texels_per_metre, 1e-9});
      // Resolution where the detail is: a generated chart whose need is
      // concentrated in part of it (a light's spot edge on a large floor) is split
      // in two and each half judged again, while that saves at least half the
      // texels and the chart is worth a seam (more than kMinSplitTexels).
      const double dmax = std::min(c.wanted_texels_per_metre, st.max_texels_per_metre);
      const double whole_cost = area * dmax * dmax;
      if (!c.from_uv1 && c.triangles.size() > 1 && whole_cost > kMinSplitTexels && own_cost < 0.5 * whole_cost) {
        Chart a, b;
        if (split_chart(c, &a, &b)) {
          pending.push_back(std::move(a));
          pending.push_back(std::move(b));
          if (stats) ++stats->split_for_detail;
          continue;
        }
      }
    }
    double d = c.wanted_texels_per_metre;
    c.clamps = 0;
    if (d > st.max_texels_per_metre) { d = st.max_texels_per_metre; c.clamps |= kClampedToMaximum; }
    int w, h;
    chart_size_px(c, d, &w, &h);
    if (w > usable || h > usable) {
      Chart a, b;
      if (split_chart(c, &a, &b)) {
        for (Chart* part : {&a, &b}) {
          part->wanted_texels_per_metre = c.wanted_texels_per_metre;
          part->texture_texels_per_metre = c.texture_texels_per_metre;
          part->detail_texels_per_metre = c.detail_texels_per_metre;
          pending.push_back(std::move(*part));
        }
        if (stats) ++stats->split_to_fit;
        continue;
      }
      // One triangle larger than the atlas: lower its density to fit.
      double m = std::max(c.extent_m.x, c.extent_m.y);
      d = std::min(d, usable / m * (1.0 - 1e-9));
      c.clamps |= kClampedToAtlas;
      chart_size_px(c, d, &w, &h);
      w = std::min(w, usable);
      h = std::min(h, usable);
    }
    c.texels_per_metre = d;
    c.width_px = w;
    c.height_px = h;
    if (stats) {
      if (c.clamps & kClampedToMaximum) ++stats->clamped_to_maximum;
      if (c.clamps & kClampedToAtlas) ++stats->clamped_to_atlas;
      if (w == 1 && h == 1) ++stats->collapsed;
    }
    charts.push_back(std::move(c));
  }
}

std::vector<double> texture_uv_per_metre(const Scene& scene, size_t texture_count) {
  std::vector<double> out(texture_count, -1.0);
  for (const Primitive& pr : scene.primitives) {
    if (pr.material < 0 || pr.material >= int(scene.materials.size())) continue;
    const Material& m = scene.materials[pr.material];
    const int slots[3] = {m.color_texture, m.ktd_texture, m.self_lum_texture};
    if (slots[0] < 0 && slots[1] < 0 && slots[2] < 0) continue;
    double least = std::numeric_limits<double>::infinity();
    for (size_t t = 0; 3 * t + 2 < pr.indices.size(); ++t) {
      const uint32_t* v = &pr.indices[3 * t];
      const glm::dvec3 e1 = pr.positions_m[v[1]] - pr.positions_m[v[0]], e2 = pr.positions_m[v[2]] - pr.positions_m[v[0]];
      const double area = 0.5 * glm::length(glm::cross(e1, e2));
      if (!(area > 0)) continue;  // bakes nothing
      double uv_area = 0;
      if (!pr.uv0.empty()) {
        const glm::dvec2 a(pr.uv0[v[1]] - pr.uv0[v[0]]), b(pr.uv0[v[2]] - pr.uv0[v[0]]);
        uv_area = 0.5 * std::fabs(a.x * b.y - a.y * b.x);
      }
      least = std::min(least, std::sqrt(uv_area / area));
    }
    if (!std::isfinite(least)) continue;
    for (int s : slots)
      if (s >= 0 && size_t(s) < texture_count) out[s] = out[s] < 0 ? least : std::min(out[s], least);
  }
  return out;
}

int first_reachable_level(int width, int height, double uv_per_metre, double max_texels_per_metre) {
  if (!(uv_per_metre > 0) || !(max_texels_per_metre > 0) || width <= 0 || height <= 0) return 0;
  // The texture's density where it is coarsest, against the densest chart.
  const double ratio = uv_per_metre * std::sqrt(double(width) * height) / (1.01 * max_texels_per_metre);
  if (!(ratio >= 2.0)) return 0;
  return std::min(int(std::floor(std::log2(ratio))), 30);
}

}  // namespace lumitex
