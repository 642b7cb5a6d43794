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

// Shown triangles in a bounding-volume hierarchy, for finding the surface an
// output shows nearest a sample point, whatever its triangulation.
class ShownIndex {
public:
  explicit ShownIndex(const ShownScene& s) : scene_(s) {
    const size_t n = s.triangles.size();
    order_.resize(n);
    for (uint32_t i = 0; i < n; ++i) order_[i] = i;
    centroid_.resize(n);
    for (size_t i = 0; i < n; ++i) centroid_[i] = (s.triangles[i].p[0] + s.triangles[i].p[1] + s.triangles[i].p[2]) / 3.0;
    if (n) build(0, uint32_t(n));
  }
  // The shown triangle nearest q (within `tolerance`) that faces the way n does,
  // and the barycentric coordinates of the point on it nearest q; -1 if none.
  int find(const glm::dvec3& q, const glm::dvec3& n, double tolerance, double b[3]) const {
    if (nodes_.empty()) return -1;
    int best = -1;
    double best_d2 = tolerance * tolerance;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top) {
      const Node& nd = nodes_[stack[--top]];
      glm::dvec3 d = glm::max(glm::max(nd.lo - q, q - nd.hi), glm::dvec3(0.0));
      if (glm::dot(d, d) > best_d2) continue;
      if (nd.count) {
        for (uint32_t k = nd.first; k < nd.first + nd.count; ++k) {
          const ShownTriangle& t = scene_.triangles[order_[k]];
          if (glm::dot(glm::cross(t.p[1] - t.p[0], t.p[2] - t.p[0]), n) <= 0.0) continue;
          double bb[3];
          glm::dvec3 c = closest_point(t, q, bb);
          double d2 = glm::dot(c - q, c - q);
          if (d2 <= best_d2) {
            best_d2 = d2;
            best = int(order_[k]);
            b[0] = bb[0]; b[1] = bb[1]; b[2] = bb[2];
          }
        }
      } else if (top + 2 <= 128) {
        stack[top++] = nd.first;
        stack[top++] = nd.right;
      }
    }
    return best;
  }

private:
  struct Node {
    glm::dvec3 lo{1e300}, hi{-1e300};
    uint32_t first = 0, count = 0;  // leaf: triangles order_[first..first+count); inner: children first and right
    uint32_t right = 0;
  };
  uint32_t build(uint32_t begin, uint32_t end) {
    uint32_t id = uint32_t(nodes_.size());
    nodes_.emplace_back();
    Node nd;
    glm::dvec3 clo(1e300), chi(-1e300);
    for (uint32_t k = begin; k < end; ++k) {
      const ShownTriangle& t = scene_.triangles[order_[k]];
      for (const glm::dvec3& p : t.p) { nd.lo = glm::min(nd.lo, p); nd.hi = glm::max(nd.hi, p); }
      clo = glm::min(clo, centroid_[order_[k]]); chi = glm::max(chi, centroid_[order_[k]]);
    }
    if (end - begin <= 4) {
      nd.first = begin;
      nd.count = end - begin;
      nodes_[id] = nd;
      return id;
    }
    glm::dvec3 ext = chi - clo;
    int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](uint32_t a, uint32_t b) {
      return centroid_[a][axis] < centroid_[b][axis] || (centroid_[a][axis] == centroid_[b][axis] && a < b);
    });
    nd.first = build(begin, mid);
    nd.right = build(mid, end);
    nd.count = 0;
    nodes_[id] = nd;
    return id;
  }
  // Closest point of a triangle to p (Ericson, Real-Time Collision Detection 5.1.5).
  static glm::dvec3 closest_point(const ShownTriangle& t, const glm::dvec3& p, double b[3]) {
    const glm::dvec3 &a = t.p[0], &bb = t.p[1], &c = t.p[2];
    glm::dvec3 ab = bb - a, ac = c - a, ap = p - a;
    double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    auto set = [&](double u, double v, double w) { b[0] = u; b[1] = v; b[2] = w; return u * a + v * bb + w * c; };
    if (d1 <= 0 && d2 <= 0) return set(1, 0, 0);
    glm::dvec3 bp = p - bb;
    double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return set(0, 1, 0);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) { double v = d1 / (d1 - d3); return set(1 - v, v, 0); }
    glm::dvec3 cp = p - c;
    double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return set(0, 0, 1);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) { double w = d2 / (d2 - d6); return set(1 - w, 0, w); }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
      return set(0, 1 - w, w);
    }
    double denom = 1.0 / (va + vb + vc);
    double v = vb * denom, w = vc * denom;
    return set(1 - v - w, v, w);
  }
  const ShownScene& scene_;
  std::vector<uint32_t> order_;
  std::vector<glm::dvec3> centroid_;
  std::vector<Node> nodes_;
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
  // A sample belongs to the nearest shown surface facing its way within this
  // distance (quantisation and simplification move surfaces a little).
  const double tolerance = st.surface_tolerance_m > 0 ? st.surface_tolerance_m : std::max(diag / 1000.0, 1e-9);
  r.surface_tolerance_m = tolerance;
  std::vector<ShownIndex> index;
  index.reserve(shown.size());
  for (const ShownScene& s : shown) index.emplace_back(s);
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
    TriangleShader shader(scene, tri, sd.side, BakeQuantity::Luminance);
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
      const glm::dvec3 point = b0 * p[0] + b1 * p[1] + b2 * p[2];
      for (size_t o = 0; o < shown.size(); ++o) {
        // Where this output shows the point: the nearest surface facing its way.
        double b[3];
        const int found = index[o].find(point, n_side, tolerance, b);
        if (found < 0) { ++unmatched[o]; continue; }
        const ShownTriangle& s = shown[o].triangles[size_t(found)];
        glm::vec2 uv(0.0f);
        glm::vec3 col(0.0f);
        for (int kk = 0; kk < 3; ++kk) {
          uv += float(b[kk]) * s.uv[kk];
          col += float(b[kk]) * s.color[kk];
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
