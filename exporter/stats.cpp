// Scene statistics for the display mapping: luminance (and illuminance) sampled
// over every visible surface, area-weighted, in a fixed pattern, so the tone
// mapping's parameters do not depend on texel densities, atlases or threads.
#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "exporter/pipeline.h"
#include "exporter/shading.h"

namespace lumitex {

namespace {

// Log-spaced histogram bins: 1e-8 .. 1e10, 64 bins per decade; bin 0 holds zero.
constexpr double kHistLo = -8.0, kHistHi = 10.0;
constexpr int kBinsPerDecade = 64;
constexpr int kBins = int((kHistHi - kHistLo) * kBinsPerDecade) + 2;

int bin_of(double y) {
  if (!(y > 0)) return 0;
  double b = (std::log10(y) - kHistLo) * kBinsPerDecade;
  return 1 + std::clamp(int(b), 0, kBins - 2);
}
double bin_value(int b) { return b == 0 ? 0.0 : std::pow(10.0, kHistLo + (b - 0.5) / kBinsPerDecade); }

struct Acc {
  double area = 0, sum_log = 0, max_nits = 0, max_lux = 0;
  double min_pos_nits = 1e300, min_pos_lux = 1e300;
  size_t samples = 0;
  std::vector<double> hist_nits, hist_lux;
  Acc() : hist_nits(kBins, 0.0), hist_lux(kBins, 0.0) {}
  void add(double w, double nits, double lux) {
    area += w;
    sum_log += w * std::log(1e-4 + nits);
    hist_nits[bin_of(nits)] += w;
    hist_lux[bin_of(lux)] += w;
    ++samples;
    peak(nits, lux);
  }
  void peak(double nits, double lux) {
    max_nits = std::max(max_nits, nits);
    max_lux = std::max(max_lux, lux);
    if (nits > 0) min_pos_nits = std::min(min_pos_nits, nits);
    if (lux > 0) min_pos_lux = std::min(min_pos_lux, lux);
  }
  void join(const Acc& o) {
    area += o.area; sum_log += o.sum_log; samples += o.samples;
    max_nits = std::max(max_nits, o.max_nits); max_lux = std::max(max_lux, o.max_lux);
    min_pos_nits = std::min(min_pos_nits, o.min_pos_nits); min_pos_lux = std::min(min_pos_lux, o.min_pos_lux);
    for (int i = 0; i < kBins; ++i) { hist_nits[i] += o.hist_nits[i]; hist_lux[i] += o.hist_lux[i]; }
  }
};

void percentiles(const std::vector<double>& hist, double total, std::array<double, 5>& out) {
  const double q[5] = {0.01, 0.05, 0.5, 0.95, 0.99};
  double cum = 0;
  int k = 0;
  for (int b = 0; b < kBins && k < 5; ++b) {
    cum += hist[b];
    while (k < 5 && cum >= q[k] * total) out[k++] = bin_value(b);
  }
  while (k < 5) out[k++] = bin_value(kBins - 1);
}

}  // namespace

SceneStats compute_scene_stats(const Scene& scene, const Surface& surface, size_t budget, double max_texels_per_metre) {
  const double total_area = std::max(surface.area_m2, 1e-300);
  // parallel_deterministic_reduce splits the same way whatever the thread count,
  // so the floating-point sums are the same bytes every run.
  Acc acc = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<size_t>(0, surface.triangles.size(), 4096), Acc(),
      [&](const tbb::blocked_range<size_t>& r, Acc a) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const SurfaceTriangle& t = surface.triangles[i];
          const Primitive& pr = scene.primitives[t.prim];
          const Material& m = scene.materials[pr.material];
          glm::dvec3 p[3];
          triangle_positions(scene, t, p);
          double area = 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
          // k*k congruent sub-triangles, sampled at their centroids.
          double want = double(budget) * area / total_area;
          int k = std::clamp(int(std::ceil(std::sqrt(want))), 1, 16);
          double w = area / (k * k);
          for (int side = 0; side < (m.double_sided ? 2 : 1); ++side) {
            TriangleShader lum(scene, t, side, BakeQuantity::Luminance);
            TriangleShader ill(scene, t, side, BakeQuantity::Illuminance);
            if (!lum.linear() && max_texels_per_metre > 0 && !pr.uv0.empty()) {
              const glm::dvec2 a(lum.uv0(1) - lum.uv0(0)), b(lum.uv0(2) - lum.uv0(0));
              const double uv_area = 0.5 * std::fabs(a.x * b.y - a.y * b.x);
              if (uv_area > 0) lum.set_footprint(max_texels_per_metre * max_texels_per_metre * area / uv_area);
            }
            // A textured corner is sampled at the footprint's level too (vertex_value is a linear shader's only).
            for (int v = 0; v < 3; ++v)
              a.peak(luminance_y(lum.linear() ? lum.vertex_value(v) : lum.eval(v == 1, v == 2)), luminance_y(ill.vertex_value(v)));
            for (int u = 0; u < k; ++u)
              for (int v = 0; u + v < k; ++v) {
                double b1 = (u + 1.0 / 3) / k, b2 = (v + 1.0 / 3) / k;
                a.add(w, luminance_y(lum.eval(b1, b2)), luminance_y(ill.eval(b1, b2)));
                if (u + v < k - 1) {
                  b1 = (u + 2.0 / 3) / k; b2 = (v + 2.0 / 3) / k;
                  a.add(w, luminance_y(lum.eval(b1, b2)), luminance_y(ill.eval(b1, b2)));
                }
              }
          }
        }
        return a;
      },
      [](Acc a, const Acc& b) { a.join(b); return a; });

  SceneStats s;
  s.area_m2 = acc.area;
  s.samples = acc.samples;
  s.log_average_nits = acc.area > 0 ? std::exp(acc.sum_log / acc.area) : 0.0;
  s.max_nits = acc.max_nits;
  s.max_lux = acc.max_lux;
  s.min_positive_nits = acc.min_pos_nits < 1e300 ? acc.min_pos_nits : 0.0;
  s.min_positive_lux = acc.min_pos_lux < 1e300 ? acc.min_pos_lux : 0.0;
  percentiles(acc.hist_nits, acc.area, s.luminance_percentiles_nits);
  percentiles(acc.hist_lux, acc.area, s.illuminance_percentiles_lux);
  return s;
}

}  // namespace lumitex
