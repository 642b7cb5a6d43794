#include "exporter/measure.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "exporter/shading.h"
#include "exporter/texture.h"
#include "exporter/tonemap.h"

namespace lumitex {

double AnalyticLights::illuminance(const glm::dvec3& p, const glm::dvec3& n) const {
  double e = ambient_lux;
  for (const AnalyticLight& L : lights) {
    glm::dvec3 d = L.position - p;
    double r2 = glm::dot(d, d);
    if (!(r2 > 0)) continue;
    glm::dvec3 l = d / std::sqrt(r2);
    double c = glm::dot(n, l);
    if (c <= 0) continue;
    double f = 1.0;
    if (L.spot) {
      double ca = glm::dot(glm::normalize(L.direction), -l);
      if (ca >= L.cos_inner) f = 1.0;
      else if (ca <= L.cos_outer) f = 0.0;
      else {
        double t = (ca - L.cos_outer) / (L.cos_inner - L.cos_outer);
        f = t * t * (3.0 - 2.0 * t);
      }
    }
    e += L.intensity_cd * f * c / r2;
  }
  return e;
}

namespace {

glm::dvec3 srgb_to_lab(const glm::dvec3& srgb8) {
  auto lin = [](double c) {
    c = std::clamp(c / 255.0, 0.0, 1.0);
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  double r = lin(srgb8.x), g = lin(srgb8.y), b = lin(srgb8.z);
  // sRGB (D65) to XYZ, normalised by the D65 white.
  double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  double y = (0.2126729 * r + 0.7151522 * g + 0.0721750 * b);
  double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / 1.08883;
  auto f = [](double t) { return t > 216.0 / 24389.0 ? std::cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0; };
  double fx = f(x), fy = f(y), fz = f(z);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

double deg(double rad) { return rad * 180.0 / M_PI; }
double rad(double d) { return d * M_PI / 180.0; }

}  // namespace

double ciede2000_srgb(const glm::dvec3& a8, const glm::dvec3& b8) { return ciede2000_lab(srgb_to_lab(a8), srgb_to_lab(b8)); }

double ciede2000_lab(const glm::dvec3& a, const glm::dvec3& b) {
  // Sharma, Wu, Dalal 2005, "The CIEDE2000 color-difference formula".
  const double L1 = a.x, a1 = a.y, b1 = a.z, L2 = b.x, a2 = b.y, b2 = b.z;
  const double C1 = std::hypot(a1, b1), C2 = std::hypot(a2, b2), Cm = 0.5 * (C1 + C2);
  const double Cm7 = std::pow(Cm, 7.0);
  const double G = 0.5 * (1.0 - std::sqrt(Cm7 / (Cm7 + std::pow(25.0, 7.0))));
  const double a1p = (1.0 + G) * a1, a2p = (1.0 + G) * a2;
  const double C1p = std::hypot(a1p, b1), C2p = std::hypot(a2p, b2);
  auto hue = [](double bb, double ap) {
    if (bb == 0.0 && ap == 0.0) return 0.0;
    double h = deg(std::atan2(bb, ap));
    return h < 0 ? h + 360.0 : h;
  };
  const double h1p = hue(b1, a1p), h2p = hue(b2, a2p);
  const double dLp = L2 - L1, dCp = C2p - C1p;
  double dhp = 0.0;
  if (C1p * C2p != 0.0) {
    dhp = h2p - h1p;
    if (dhp > 180.0) dhp -= 360.0;
    else if (dhp < -180.0) dhp += 360.0;
  }
  const double dHp = 2.0 * std::sqrt(C1p * C2p) * std::sin(rad(dhp / 2.0));
  const double Lpm = 0.5 * (L1 + L2), Cpm = 0.5 * (C1p + C2p);
  double hpm = h1p + h2p;
  if (C1p * C2p != 0.0) {
    if (std::fabs(h1p - h2p) <= 180.0) hpm = 0.5 * (h1p + h2p);
    else hpm = (h1p + h2p < 360.0) ? 0.5 * (h1p + h2p + 360.0) : 0.5 * (h1p + h2p - 360.0);
  }
  const double T = 1.0 - 0.17 * std::cos(rad(hpm - 30.0)) + 0.24 * std::cos(rad(2.0 * hpm)) +
                   0.32 * std::cos(rad(3.0 * hpm + 6.0)) - 0.20 * std::cos(rad(4.0 * hpm - 63.0));
  const double dTheta = 30.0 * std::exp(-((hpm - 275.0) / 25.0) * ((hpm - 275.0) / 25.0));
  const double Cpm7 = std::pow(Cpm, 7.0);
  const double Rc = 2.0 * std::sqrt(Cpm7 / (Cpm7 + std::pow(25.0, 7.0)));
  const double Sl = 1.0 + 0.015 * (Lpm - 50.0) * (Lpm - 50.0) / std::sqrt(20.0 + (Lpm - 50.0) * (Lpm - 50.0));
  const double Sc = 1.0 + 0.045 * Cpm, Sh = 1.0 + 0.015 * Cpm * T;
  const double Rt = -std::sin(rad(2.0 * dTheta)) * Rc;
  const double tl = dLp / Sl, tc = dCp / Sc, th = dHp / Sh;
  return std::sqrt(tl * tl + tc * tc + th * th + Rt * tc * th);
}

namespace {

// Display value in 8-bit units (float, no dither) of a scene value.
glm::dvec3 exact_display(const DisplayMapping& m, const glm::vec3& value) {
  if (m.false_color) {
    const glm::u8vec3& c = m.table.colors[m.table.band_of(luminance_y(value))];
    return glm::dvec3(c.r, c.g, c.b);
  }
  glm::vec3 v = m.tone.map(value);
  glm::dvec3 out;
  for (int k = 0; k < 3; ++k) out[k] = 255.0 * SrgbEncoder::srgb_from_linear(v[k]);
  return out;
}

// Shown triangles binned by centroid, for finding the one under a sample.
class ShownIndex {
public:
  ShownIndex(const ShownScene& s, double cell) : scene_(s), cell_(cell) {
    for (size_t i = 0; i < s.triangles.size(); ++i) grid_[key(centroid(s.triangles[i]))].push_back(uint32_t(i));
  }
  // The shown triangle whose centroid is nearest `c` (within one cell) and that
  // faces the same way as `n`; -1 if none.
  int find(const glm::dvec3& c, const glm::dvec3& n) const {
    const glm::i64vec3 q = cell_of(c);
    int best = -1;
    double best_d = cell_ * cell_;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = grid_.find(pack(q + glm::i64vec3(dx, dy, dz)));
          if (it == grid_.end()) continue;
          for (uint32_t t : it->second) {
            const ShownTriangle& st = scene_.triangles[t];
            glm::dvec3 d = centroid(st) - c;
            double d2 = glm::dot(d, d);
            if (d2 > best_d) continue;
            if (glm::dot(glm::cross(st.p[1] - st.p[0], st.p[2] - st.p[0]), n) <= 0.0) continue;
            best_d = d2;
            best = int(t);
          }
        }
    return best;
  }

private:
  static glm::dvec3 centroid(const ShownTriangle& t) { return (t.p[0] + t.p[1] + t.p[2]) / 3.0; }
  glm::i64vec3 cell_of(const glm::dvec3& c) const {
    return glm::i64vec3(int64_t(std::floor(c.x / cell_)), int64_t(std::floor(c.y / cell_)), int64_t(std::floor(c.z / cell_)));
  }
  static uint64_t pack(const glm::i64vec3& q) {
    return (uint64_t(q.x & 0x1FFFFF) << 42) | (uint64_t(q.y & 0x1FFFFF) << 21) | uint64_t(q.z & 0x1FFFFF);
  }
  uint64_t key(const glm::dvec3& c) const { return pack(cell_of(c)); }
  const ShownScene& scene_;
  double cell_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid_;
};

struct Collector {
  std::vector<double> err, de;
  void add(const glm::dvec3& shown, const glm::dvec3& exact) {
    glm::dvec3 d = glm::abs(shown - exact);
    err.push_back(std::max({d.x, d.y, d.z}));
    de.push_back(ciede2000_srgb(shown, exact));
  }
  ErrorStats stats() {
    ErrorStats s;
    s.points = err.size();
    if (err.empty()) return s;
    auto pct = [](std::vector<double>& v, double q) {
      std::sort(v.begin(), v.end());
      return v[size_t(std::floor(q * double(v.size() - 1)))];
    };
    double sum = 0, sum_de = 0;
    for (double e : err) sum += e;
    for (double e : de) sum_de += e;
    s.mean = sum / double(err.size());
    s.de_mean = sum_de / double(de.size());
    s.p99 = pct(err, 0.99);
    s.max = err.back();
    s.de_p95 = pct(de, 0.95);
    return s;
  }
};

}  // namespace

MeasureResult measure_errors(const Scene& scene, const DisplayMapping& mapping, const std::vector<ShownScene>& shown,
                             const MeasureSettings& st) {
  MeasureResult r;
  r.analytic = st.analytic != nullptr;
  const Surface surface = collect_surface(scene);
  // The visible sides and their area.
  struct Side { uint32_t tri; int side; double area; };
  std::vector<Side> sides;
  glm::dvec3 lo(1e300), hi(-1e300);
  for (uint32_t t = 0; t < surface.triangles.size(); ++t) {
    glm::dvec3 p[3];
    triangle_positions(scene, surface.triangles[t], p);
    for (const glm::dvec3& q : p) { lo = glm::min(lo, q); hi = glm::max(hi, q); }
    double a = 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    const Material& m = scene.materials[scene.primitives[surface.triangles[t].prim].material];
    sides.push_back({t, 0, a});
    if (m.double_sided) sides.push_back({t, 1, a});
  }
  double total = 0;
  for (const Side& s : sides) total += s.area;
  r.area_m2 = total;
  if (!(total > 0) || st.samples == 0) return r;
  const double diag = glm::length(hi - lo);
  // Centroid bins a few thousandths of the scene across: a sample's triangle and
  // its shown copy (moved only by quantisation) share or neighbour a bin.
  const double cell = std::max(diag / 4096.0, 1e-9);
  std::vector<ShownIndex> index;
  index.reserve(shown.size());
  for (const ShownScene& s : shown) index.emplace_back(s, cell);
  std::vector<Collector> all(shown.size()), spot(shown.size()), all_a(shown.size()), spot_a(shown.size());
  std::vector<size_t> unmatched(shown.size(), 0);
  Collector imap_a, imap_a_spot;

  // Samples per side by error diffusion of N * area / total; positions from the
  // R2 low-discrepancy sequence (Roberts 2018), warped uniformly onto the triangle.
  const double a1 = 0.7548776662466927, a2 = 0.5698402909980532;
  double carry = 0.0;
  uint64_t seq = 0;
  for (const Side& sd : sides) {
    carry += double(st.samples) * sd.area / total;
    const size_t k = size_t(std::floor(carry));
    carry -= double(k);
    if (k == 0) continue;
    const SurfaceTriangle& tri = surface.triangles[sd.tri];
    glm::dvec3 p[3];
    triangle_positions(scene, tri, p);
    const glm::dvec3 n = glm::normalize(glm::cross(p[1] - p[0], p[2] - p[0]));
    const glm::dvec3 n_side = sd.side ? -n : n;
    const glm::dvec3 c = (p[0] + p[1] + p[2]) / 3.0;
    TriangleShader shader(scene, tri, sd.side, BakeQuantity::Luminance);
    // Where each output shows this side, and which of its corners is which.
    std::vector<int> found(shown.size());
    std::vector<std::array<int, 3>> corner(shown.size());
    for (size_t o = 0; o < shown.size(); ++o) {
      found[o] = index[o].find(c, n_side);
      if (found[o] < 0) continue;
      const ShownTriangle& s = shown[o].triangles[size_t(found[o])];
      for (int kk = 0; kk < 3; ++kk) {
        double best = 1e300;
        for (int j = 0; j < 3; ++j) {
          double d = glm::length(s.p[j] - p[kk]);
          if (d < best) { best = d; corner[o][kk] = j; }
        }
      }
    }
    for (size_t i = 0; i < k; ++i, ++seq) {
      double u = std::fmod(0.5 + a1 * double(seq + 1), 1.0), v = std::fmod(0.5 + a2 * double(seq + 1), 1.0);
      double su = std::sqrt(u);
      double b1 = su * (1.0 - v), b2 = su * v, b0 = 1.0 - b1 - b2;
      const glm::vec3 value = shader.eval(b1, b2);
      const glm::dvec3 exact = exact_display(mapping, value);
      const bool in_spot = !mapping.false_color && mapping.tone.map_y(luminance_y(value)) > st.spot_threshold;
      ++r.points;
      if (in_spot) ++r.spot_points;
      glm::dvec3 exact_a(0.0);
      bool spot_a_flag = false;
      if (st.analytic) {
        const glm::dvec3 q = b0 * p[0] + b1 * p[1] + b2 * p[2];
        const float ef = float(st.analytic->illuminance(q, n)), eb = float(st.analytic->illuminance(q, -n));
        const glm::vec3 va = shader.eval_with(b1, b2, glm::vec3(ef), glm::vec3(eb));
        exact_a = exact_display(mapping, va);
        spot_a_flag = !mapping.false_color && mapping.tone.map_y(luminance_y(va)) > st.spot_threshold;
        imap_a.add(exact, exact_a);
        if (spot_a_flag) imap_a_spot.add(exact, exact_a);
      }
      const double b[3] = {b0, b1, b2};
      for (size_t o = 0; o < shown.size(); ++o) {
        if (found[o] < 0) { ++unmatched[o]; continue; }
        const ShownTriangle& s = shown[o].triangles[size_t(found[o])];
        glm::vec2 uv(0.0f);
        glm::vec3 col(0.0f);
        for (int kk = 0; kk < 3; ++kk) {
          uv += float(b[kk]) * s.uv[corner[o][kk]];
          col += float(b[kk]) * s.color[corner[o][kk]];
        }
        glm::vec3 lin = col;
        if (s.texture >= 0) {
          const Texture& tx = shown[o].textures[size_t(s.texture)];
          lin *= glm::vec3(sample_level(tx.levels[0], tx.wrap_s, tx.wrap_t, uv));
        }
        glm::dvec3 disp;
        for (int ch = 0; ch < 3; ++ch) disp[ch] = 255.0 * SrgbEncoder::srgb_from_linear(lin[ch]);
        all[o].add(disp, exact);
        if (in_spot) spot[o].add(disp, exact);
        if (st.analytic) {
          all_a[o].add(disp, exact_a);
          if (spot_a_flag) spot_a[o].add(disp, exact_a);
        }
      }
    }
  }
  for (size_t o = 0; o < shown.size(); ++o) {
    OutputErrors e;
    e.name = shown[o].name;
    e.unmatched = unmatched[o];
    e.all = all[o].stats();
    e.spot = spot[o].stats();
    if (st.analytic) {
      e.all_analytic = all_a[o].stats();
      e.spot_analytic = spot_a[o].stats();
    }
    r.outputs.push_back(e);
  }
  if (st.analytic) {
    r.imap_vs_analytic = imap_a.stats();
    r.imap_vs_analytic_spot = imap_a_spot.stats();
  }
  return r;
}

}  // namespace lumitex
